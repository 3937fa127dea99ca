#include "damprig/acquisition/recording_writer.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "acquisition_test_support.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/signal_generator.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/version.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::acquisition;
using damprig::test::TempDir;

namespace {

SignalSpec noisy_spec() {
  SignalSpec s;
  s.mesh.rpm = 1500;
  s.mesh.teeth = 23;
  s.axes[0].white_noise_rms_m_per_s2 = 0.1;
  s.seed = 7;
  return s;
}

RecordingMeta meta() {
  RecordingMeta m = damprig::test::sample_recording(1).meta;
  m.software_version.clear();  // filled by the writer
  m.git_hash.clear();
  return m;
}

nlohmann::json loader_digest(const std::filesystem::path& p) {
  const auto r = damprig::test::run_process(
      {damprig::test::system_python(),
       (damprig::test::source_dir() / "docs/examples/load_recording.py").string(), p.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  return nlohmann::json::parse(r.out);
}

}  // namespace

TEST_CASE("streamed blocks of any size read back as one float32 recording", "[acquisition][io]") {
  TempDir dir;
  const auto path = dir / "s.h5";
  SignalGenerator gen(noisy_spec(), 500);
  SignalGenerator ref(noisy_spec(), 500);
  RecordingWriterOptions opt;
  opt.chunk_frames = 1000;
  {
    RecordingWriter w(path, meta(), gen.channels(), 5120.0, 500, opt);
    for (std::size_t n : {1, 333, 1000, 4096, 7}) w.append(gen.next(n));
    CHECK(w.frames_committed() == 5000);  // five full chunks committed automatically
    w.flush();
    CHECK(w.frames_committed() == 5437);
    w.close();
    w.close();  // idempotent
  }
  const Recording r = read_recording(path);
  const SignalBlock expect = ref.next(5437);
  REQUIRE(r.data.n_samples() == 5437);
  CHECK(r.data.first_sample_index() == 500);
  std::size_t mismatches = 0;
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t i = 0; i < 5437; ++i) {
      if (r.data.channel(c)[i] != static_cast<float>(expect.channel(c)[i])) ++mismatches;
    }
  }
  CHECK(mismatches == 0);
  CHECK(r.meta.software_version == kVersion);
  CHECK(r.meta.rig_id == "rig-2");
  CHECK(loader_digest(path)["clean_close"] == true);
}

TEST_CASE("gaps are NaN rows plus a gap-table entry, time stays index-true", "[acquisition][io]") {
  TempDir dir;
  const auto path = dir / "g.h5";
  SignalGenerator gen(noisy_spec());
  {
    RecordingWriter w(path, meta(), gen.channels(), 5120.0);
    w.append(gen.next(100));
    // Declared ahead of the samples: the writer fills 20 NaN rows.
    w.add_gap({100, 20, GapCause::kDeviceOverrun});
    SignalBlock b = gen.next(50);
    CHECK_THROWS_AS(w.append(b), DataError);  // starts at 100, inside the declared gap
    b.set_first_sample_index(120);
    w.append(b);
    // Listed after the fact: rows [130, 135) already hold what the caller wrote.
    w.add_gap({130, 5, GapCause::kCorrupt});
    CHECK_THROWS_AS(w.add_gap({500, 5, GapCause::kCorrupt}), DataError);
    CHECK_THROWS_AS(w.add_gap({160, 20, GapCause::kCorrupt}), DataError);
    CHECK_THROWS_AS(w.add_gap({170, 0, GapCause::kCorrupt}), DataError);
    SignalBlock wrong(triaxial_channels(), 10, 5120.0, 999);
    CHECK_THROWS_AS(w.append(wrong), DataError);
    SignalBlock two(std::vector<ChannelInfo>(2), 10, 5120.0, 170);
    CHECK_THROWS_AS(w.append(two), DataError);
    SignalBlock rate(triaxial_channels(), 10, 5000.0, 170);
    CHECK_THROWS_AS(w.append(rate), DataError);
    w.close();
  }
  const Recording r = read_recording(path);
  REQUIRE(r.data.n_samples() == 170);
  CHECK(std::isnan(r.data.channel(0)[100]));
  CHECK(std::isnan(r.data.channel(2)[119]));
  CHECK_FALSE(std::isnan(r.data.channel(0)[120]));
  CHECK(r.gaps ==
        std::vector<Gap>{{100, 20, GapCause::kDeviceOverrun}, {130, 5, GapCause::kCorrupt}});
  CHECK(r.frames_lost() == 25);
}

TEST_CASE("fdatasync follows its cadence, bad options are ConfigError", "[acquisition][io]") {
  TempDir dir;
  SignalGenerator gen(noisy_spec());
  RecordingWriterOptions opt;
  opt.chunk_frames = 512;
  opt.fdatasync_every = 2;
  RecordingWriter w(dir / "f.h5", meta(), gen.channels(), 5120.0, 0, opt);
  w.append(gen.next(512 * 6));
  CHECK(w.fdatasync_count() == 3);
  w.close();
  opt.fdatasync_every = -1;
  CHECK_THROWS_AS(RecordingWriter(dir / "x.h5", meta(), gen.channels(), 5120.0, 0, opt),
                  ConfigError);
  CHECK_THROWS_AS(RecordingWriter(dir / "y.h5", meta(), {}, 5120.0), DataError);
  CHECK_THROWS_AS(RecordingWriter(dir / "nodir" / "z.h5", meta(), gen.channels(), 5120.0), IoError);
}

TEST_CASE("a writer killed with SIGKILL leaves every committed sample readable",
          "[acquisition][io]") {
  TempDir dir;
  const auto path = dir / "crash.h5";
  constexpr std::int64_t kChunk = 1024;
  int pipe_fd[2];
  REQUIRE(::pipe(pipe_fd) == 0);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // Child: stream forever, report every commit, pause once after the fourth.
    ::close(pipe_fd[0]);
    try {
      SignalGenerator gen(noisy_spec());
      RecordingWriterOptions opt;
      opt.chunk_frames = kChunk;
      RecordingWriter w(path, meta(), gen.channels(), 5120.0, 0, opt);
      SignalBlock block(gen.channels(), 300, 5120.0);
      std::int64_t reported = 0;
      for (std::int64_t k = 0;; ++k) {
        gen.fill(block);
        // Block k is listed with made-up read times that identify it.
        w.append(block, BlockTime{2000 + k, 1000 + k, 0, 0});
        if (w.frames_committed() != reported) {
          reported = w.frames_committed();
          if (::write(pipe_fd[1], &reported, sizeof reported) != sizeof reported) ::_exit(3);
          if (reported == 4 * kChunk) ::usleep(300000);
        }
      }
    } catch (...) {
      ::_exit(2);
    }
  }
  ::close(pipe_fd[1]);
  std::int64_t last = 0;
  auto read_report = [&] {
    std::int64_t v = 0;
    REQUIRE(::read(pipe_fd[0], &v, sizeof v) == sizeof v);
    last = v;
  };
  while (last < 4 * kChunk) read_report();

  // While the writer is alive (paused), the file is already readable as a live SWMR file.
  {
    damprig::test::ExpectWarnings w;
    const Recording live = read_recording(path);
    CHECK(live.data.n_samples() >= static_cast<std::size_t>(4 * kChunk));
    CHECK(w.messages().size() == 1);
  }
  // Let it run on, then kill it mid-stream.
  while (last < 12 * kChunk) read_report();
  REQUIRE(::kill(child, SIGKILL) == 0);
  int status = 0;
  ::waitpid(child, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  // Drain commits reported after the last one read.
  std::int64_t v = 0;
  while (::read(pipe_fd[0], &v, sizeof v) == sizeof v) last = v;
  ::close(pipe_fd[0]);

  Recording r;
  {
    damprig::test::ExpectWarnings w;
    r = read_recording(path);
    REQUIRE(w.messages().size() == 1);
    CHECK_THAT(w.messages()[0], Catch::Contains("not closed cleanly"));
  }
  // Every reported commit is there; nothing past a commit boundary is invented.
  CHECK(static_cast<std::int64_t>(r.data.n_samples()) >= last);
  CHECK(r.data.n_samples() % kChunk == 0);
  SignalGenerator ref(noisy_spec());
  const SignalBlock expect = ref.next(r.data.n_samples());
  std::size_t mismatches = 0;
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t i = 0; i < r.data.n_samples(); ++i) {
      if (r.data.channel(c)[i] != static_cast<float>(expect.channel(c)[i])) ++mismatches;
    }
  }
  CHECK(mismatches == 0);
  // The block table lists exactly the blocks whose samples are all committed.
  const BlockTable t = read_block_table(path);
  const std::int64_t n = static_cast<std::int64_t>(r.data.n_samples());
  REQUIRE(static_cast<std::int64_t>(t.blocks.size()) == n / 300);
  bool rows_ok = true;
  for (std::int64_t k = 0; k < n / 300; ++k) {
    rows_ok &= t.blocks[k] == BlockRecord{300 * k, 300, {2000 + k, 1000 + k, 0, 0}};
  }
  CHECK(rows_ok);
  damprig::test::check_same_meta(meta(), [&] {
    RecordingMeta m = r.meta;
    m.software_version.clear();
    m.git_hash.clear();
    return m;
  }());

  // h5py opens the crashed file too (the loader falls back to a SWMR reader).
  const auto j = loader_digest(path);
  CHECK(j["n_frames"] == r.data.n_samples());
  CHECK(j["clean_close"] == false);
  CHECK(j["n_blocks"] == t.blocks.size());
  CHECK(j["last_row"][0].get<double>() == r.data.channel(0)[r.data.n_samples() - 1]);
  // The file was not modified by reading it (no flag clearing, no truncation).
  damprig::test::ExpectWarnings again;
  CHECK(read_recording(path).data.n_samples() == r.data.n_samples());
}
