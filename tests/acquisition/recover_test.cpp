// recover_recording on files damaged as rigs damage them: a writer stopped by the file-size
// limit mid-stream (EFBIG truncates the file as a full disk does), a writer killed with
// SIGKILL, and a clean file. The recovered samples are compared with the generator that wrote
// them, sample for sample; the damaged file is checked to be unchanged.
#include "damprig/acquisition/recover.hpp"

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/recording_writer.hpp"
#include "damprig/acquisition/signal_generator.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::acquisition;
using damprig::test::TempDir;

namespace recover_test {

constexpr std::int64_t kChunk = 1024;
constexpr std::int64_t kBlock = 300;
// Samples [kGapAt, kGapAt + kGapLength) are declared lost, as a device overrun would.
constexpr std::int64_t kGapAt = 3000;
constexpr std::int64_t kGapLength = 200;

SignalSpec spec() {
  SignalSpec s;
  s.mesh.rpm = 1500;
  s.mesh.teeth = 23;
  s.axes[0].white_noise_rms_m_per_s2 = 0.1;
  s.seed = 11;
  return s;
}

RecordingMeta meta() {
  RecordingMeta m;
  m.rig_id = "bench-2";
  m.condition_id = "rpm1500_none";
  m.trial = 3;
  m.operating_point.rpm = 1500;
  m.gears.pinion_teeth = 23;
  m.config_toml = "[recorder]\nchunk = 1024\n";
  return m;
}

// Streams blocks of kBlock with made-up read times (block k: host_mono 1000 + k) and the gap,
// reporting each commit through `fd`. Returns when the writer throws.
void stream(const std::filesystem::path& path, int fd, std::int64_t max_frames) {
  SignalGenerator gen(spec());
  RecordingWriterOptions opt;
  opt.chunk_frames = kChunk;
  opt.fdatasync_every = 0;
  RecordingWriter w(path, meta(), gen.channels(), 5120.0, 0, opt);
  SignalBlock block(gen.channels(), kBlock, 5120.0);
  std::int64_t reported = 0;
  for (std::int64_t k = 0; w.next_sample_index() < max_frames; ++k) {
    if (w.next_sample_index() == kGapAt) {
      w.add_gap({kGapAt, kGapLength, GapCause::kDeviceOverrun});
      gen.next(kGapLength);  // the generator moves on as the device did
    }
    gen.fill(block);
    block.set_first_sample_index(w.next_sample_index());
    w.append(block, BlockTime{2000 + k, 1000 + k, 0, 0});
    if (w.frames_committed() != reported) {
      reported = w.frames_committed();
      if (::write(fd, &reported, sizeof reported) != sizeof reported) ::_exit(3);
    }
  }
  w.close();
}

std::string bytes_of(const std::filesystem::path& p) { return damprig::test::slurp(p); }

// The samples the writer was given: the generator's, NaN in the gap, as float32.
void check_samples(const Recording& r) {
  SignalGenerator ref(spec());
  const auto n = static_cast<std::int64_t>(r.data.n_samples());
  const SignalBlock expect = ref.next(static_cast<std::size_t>(n));
  std::size_t mismatches = 0;
  for (std::size_t c = 0; c < r.data.n_channels(); ++c) {
    for (std::int64_t i = 0; i < n; ++i) {
      const double got = r.data.channel(c)[static_cast<std::size_t>(i)];
      if (i >= kGapAt && i < kGapAt + kGapLength) {
        mismatches += std::isnan(got) ? 0 : 1;
      } else {
        mismatches += got == static_cast<float>(expect.channel(c)[static_cast<std::size_t>(i)]) ? 0 : 1;
      }
    }
  }
  CHECK(mismatches == 0);
}

// Block rows as stream() wrote them, up to the recovered samples' end.
void check_blocks(const BlockTable& t, std::int64_t n) {
  std::int64_t start = 0, k = 0;
  bool ok = true;
  for (const auto& b : t.blocks) {
    if (start == kGapAt) start += kGapLength;
    ok &= b == BlockRecord{start, kBlock, {2000 + k, 1000 + k, 0, 0}};
    start += kBlock;
    ++k;
  }
  CHECK(ok);
  // Every block whose samples were recovered is listed.
  CHECK(start <= n);
  CHECK(n - start < kBlock + kGapLength);
}

}  // namespace recover_test

TEST_CASE("recover: a recording cut short by the file-size limit keeps every intact committed row",
          "[acquisition][io][recover]") {
  namespace rt = recover_test;
  TempDir dir;
  const auto path = dir / "efbig.h5";
  int pipe_fd[2];
  REQUIRE(::pipe(pipe_fd) == 0);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::close(pipe_fd[0]);
    // A full disk and the file-size limit fail the write the same way; only the limit can be
    // set up without privileges. SIGXFSZ ignored: the write returns EFBIG instead.
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{300000, 300000};
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) ::_exit(4);
    try {
      rt::stream(path, pipe_fd[1], 1 << 30);
    } catch (const StorageError& e) {
      const std::string what = e.what();
      ::_exit(what.find("file-size limit") != std::string::npos &&
                      what.find("damprig recover") != std::string::npos &&
                      e.frames_committed > 0
                  ? 0
                  : 5);
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(6);
  }
  ::close(pipe_fd[1]);
  std::int64_t last = 0, v = 0;
  while (::read(pipe_fd[0], &v, sizeof v) == sizeof v) last = v;
  ::close(pipe_fd[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);  // a StorageError naming the cause and recover
  REQUIRE(last > 20 * rt::kChunk);

  // Truncated: the readers refuse it, pointing to recover.
  const std::string before = rt::bytes_of(path);
  try {
    read_recording(path);
    FAIL("a truncated file was read");
  } catch (const IoError& e) {
    CHECK_THAT(e.what(), Catch::Contains("truncated") && Catch::Contains("damprig recover"));
  }

  const auto out = dir / "recovered.h5";
  const RecoveryReport rep = recover_recording(path, out);
  CHECK(rep.state == "truncated");
  CHECK(rep.file_bytes < rep.expected_bytes);
  CHECK(rep.file_bytes <= 300000);
  // Every committed row, up to the storage that the truncation cut: at most the last commit's
  // chunks are lost, never a row in the middle.
  CHECK(rep.rows_committed >= last);
  CHECK(rep.rows_recovered + rep.rows_lost == rep.rows_committed);
  CHECK(rep.rows_recovered >= last - 2 * rt::kChunk);
  CHECK(rep.rows_recovered % rt::kChunk == 0);
  CHECK(rep.gaps_recovered == 1);
  CHECK(rt::bytes_of(path) == before);  // the damaged file is only read

  // The output is a clean recording: read without a warning, sample-exact.
  const Recording r = read_recording(out);
  REQUIRE(static_cast<std::int64_t>(r.data.n_samples()) == rep.rows_recovered);
  rt::check_samples(r);
  REQUIRE(r.gaps.size() == 1);
  CHECK(r.gaps[0].start_index == rt::kGapAt);
  CHECK(r.gaps[0].length == rt::kGapLength);
  CHECK(r.gaps[0].cause == GapCause::kDeviceOverrun);
  CHECK(r.meta.rig_id == "bench-2");
  CHECK(r.meta.trial == 3);
  CHECK(r.meta.config_toml == rt::meta().config_toml);
  CHECK(r.meta.extra.at("recovery.state") == "truncated");
  CHECK(r.meta.extra.at("recovery.source") == path.string());
  const BlockTable t = read_block_table(out);
  CHECK(static_cast<std::int64_t>(t.blocks.size()) == rep.blocks_recovered);
  rt::check_blocks(t, rep.rows_recovered);
}

TEST_CASE("recover: a writer killed with SIGKILL gives a clean file with every committed row",
          "[acquisition][io][recover]") {
  namespace rt = recover_test;
  TempDir dir;
  const auto path = dir / "killed.h5";
  int pipe_fd[2];
  REQUIRE(::pipe(pipe_fd) == 0);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::close(pipe_fd[0]);
    try {
      rt::stream(path, pipe_fd[1], std::int64_t{1} << 40);
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(0);
  }
  ::close(pipe_fd[1]);
  std::int64_t last = 0, v = 0;
  while (last < 10 * rt::kChunk && ::read(pipe_fd[0], &v, sizeof v) == sizeof v) last = v;
  REQUIRE(::kill(child, SIGKILL) == 0);
  int status = 0;
  ::waitpid(child, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  while (::read(pipe_fd[0], &v, sizeof v) == sizeof v) last = v;
  ::close(pipe_fd[0]);

  const std::string before = rt::bytes_of(path);
  const auto out = dir / "recovered.h5";
  const RecoveryReport rep = recover_recording(path, out);
  CHECK(rep.state == "unclosed");
  CHECK(rep.rows_lost == 0);
  CHECK(rep.rows_recovered == rep.rows_committed);
  CHECK(rep.rows_recovered >= last);
  CHECK(rt::bytes_of(path) == before);
  const Recording r = read_recording(out);  // clean: no "not closed cleanly" warning
  CHECK(static_cast<std::int64_t>(r.data.n_samples()) == rep.rows_recovered);
  rt::check_samples(r);
  CHECK(r.gaps.size() == 1);
  rt::check_blocks(read_block_table(out), rep.rows_recovered);
  CHECK(r.meta.extra.at("recovery.state") == "unclosed");
}

TEST_CASE("recover: a clean file is copied as it is, and what cannot be recovered is refused",
          "[acquisition][io][recover]") {
  namespace rt = recover_test;
  TempDir dir;
  const auto path = dir / "clean.h5";
  {
    int fd[2];
    REQUIRE(::pipe(fd) == 0);
    rt::stream(path, fd[1], 6 * rt::kChunk);
    ::close(fd[0]);
    ::close(fd[1]);
  }
  const auto rep = recover_recording(path, dir / "copy.h5");
  CHECK(rep.state == "clean");
  CHECK(rep.rows_recovered == static_cast<std::int64_t>(read_recording(path).data.n_samples()));
  const Recording a = read_recording(path), b = read_recording(dir / "copy.h5");
  CHECK(a.data.n_samples() == b.data.n_samples());
  rt::check_samples(b);
  CHECK(read_block_table(path).blocks == read_block_table(dir / "copy.h5").blocks);

  CHECK_THROWS_AS(recover_recording(path, path), ConfigError);
  {
    std::ofstream(dir / "text.h5") << "not an HDF5 file at all, just text that is long enough "
                                      "to hold a superblock if it were one";
    CHECK_THROWS_WITH(recover_recording(dir / "text.h5", dir / "x.h5"),
                      Catch::Contains("no HDF5 superblock"));
  }
  // Cut inside the file's metadata (its first 2 kB hold the superblock and root group):
  // nothing to stand on, and the message says so.
  {
    const std::string bytes = rt::bytes_of(path);
    std::ofstream(dir / "head.h5", std::ios::binary) << bytes.substr(0, 2048);
    CHECK_THROWS_WITH(recover_recording(dir / "head.h5", dir / "y.h5"),
                      Catch::Contains("cannot be recovered"));
  }
  CHECK(!std::filesystem::exists(dir / "x.h5"));
  CHECK(!std::filesystem::exists(dir / "y.h5"));
}

// Found by bench/fuzz.sh (recover target): a recording whose sample extent and committed
// counter claim more rows than the file stores had all of them allocated for before anything
// was read (14 million rows, 346 MB, for a file of 15 kB; a larger claim ended in
// std::bad_alloc), by recovery and by read_recording alike.
TEST_CASE("recover: a file claiming more committed rows than it stores is refused, not allocated",
          "[acquisition][io][recover][scipy]") {
  namespace rt = recover_test;
  TempDir dir;
  const auto path = dir / "claims.h5";
  {
    int fd[2];
    REQUIRE(::pipe(fd) == 0);
    rt::stream(path, fd[1], 2 * rt::kChunk);
    ::close(fd[0]);
    ::close(fd[1]);
  }
  std::ofstream(dir / "claim.py") << "import sys, h5py\n"
                                     "with h5py.File(sys.argv[1], 'r+') as f:\n"
                                     "    f['data/accel'].resize(2**40, axis=0)\n"
                                     "    f['acq/counters'][0] = 2**40\n";
  const auto r = damprig::test::run_process(
      {damprig::test::system_python(), (dir / "claim.py").string(), path.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto refusal = [](const auto& call) {
    try {
      call();
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no IoError");
  };
  const std::string claim = "claims 1099511627776 committed rows of 3 channels";
  CHECK_THAT(refusal([&] { read_recording(path); }),
             Catch::Contains(path.string()) && Catch::Contains(claim));
  CHECK_THAT(refusal([&] { recover_recording(path, dir / "out.h5"); }),
             Catch::Contains("cannot be recovered") && Catch::Contains(claim));
  CHECK(!std::filesystem::exists(dir / "out.h5"));
}
