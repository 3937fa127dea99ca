#pragma once
// Structure-aware mutation of HDF5 files for the hdf5 and recover harnesses.
//
// damprig writes the latest HDF5 format (superblock v3), in which every metadata block (object
// headers, B-tree nodes, heap and free-space blocks, extensible-array blocks) ends in a
// Jenkins lookup3 checksum. A byte flipped by libFuzzer in such a block makes HDF5 refuse the
// block at its checksum, so plain mutation would only ever test the checksum test. This
// mutator finds the checksummed blocks of the input before it mutates (each block: an HDF5
// signature followed, within a bound, by a checksum that matches), mutates in place so that
// offsets stay valid, and then writes every block's checksum again: the decoders behind the
// checksums (attribute, dataspace, datatype, layout and chunk-index decoding, damprig's own
// checks on what they return) see the mutated values. It also truncates at random lengths
// (what a full disk or a killed writer does to a recording) and keeps the file's 8-byte
// signature, so that every input at least reaches HDF5's superblock decoder. Files in the
// earliest format (h5py's default, MAT v7.3) carry no checksums and are mutated plainly.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <random>
#include <string_view>
#include <unordered_map>
#include <vector>

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);

namespace fuzz_hdf5 {

inline constexpr std::array<std::uint8_t, 8> kSignature = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

inline std::uint32_t rot(std::uint32_t x, int k) { return (x << k) ^ (x >> (32 - k)); }

// H5_checksum_lookup3 with initval 0, as HDF5 computes its metadata checksums.
inline std::uint32_t lookup3(const std::uint8_t* k, std::size_t length) {
  std::uint32_t a, b, c;
  a = b = c = 0xdeadbeef + static_cast<std::uint32_t>(length);
  auto word = [](const std::uint8_t* p) {
    return p[0] | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) |
           (std::uint32_t{p[3]} << 24);
  };
  while (length > 12) {
    a += word(k);
    b += word(k + 4);
    c += word(k + 8);
    a -= c; a ^= rot(c, 4); c += b;
    b -= a; b ^= rot(a, 6); a += c;
    c -= b; c ^= rot(b, 8); b += a;
    a -= c; a ^= rot(c, 16); c += b;
    b -= a; b ^= rot(a, 19); a += c;
    c -= b; c ^= rot(b, 4); b += a;
    length -= 12;
    k += 12;
  }
  switch (length) {
    case 12: c += std::uint32_t{k[11]} << 24; [[fallthrough]];
    case 11: c += std::uint32_t{k[10]} << 16; [[fallthrough]];
    case 10: c += std::uint32_t{k[9]} << 8; [[fallthrough]];
    case 9: c += k[8]; [[fallthrough]];
    case 8: b += std::uint32_t{k[7]} << 24; [[fallthrough]];
    case 7: b += std::uint32_t{k[6]} << 16; [[fallthrough]];
    case 6: b += std::uint32_t{k[5]} << 8; [[fallthrough]];
    case 5: b += k[4]; [[fallthrough]];
    case 4: a += std::uint32_t{k[3]} << 24; [[fallthrough]];
    case 3: a += std::uint32_t{k[2]} << 16; [[fallthrough]];
    case 2: a += std::uint32_t{k[1]} << 8; [[fallthrough]];
    case 1: a += k[0]; break;
    case 0: return c;
  }
  c ^= b; c -= rot(b, 14);
  a ^= c; a -= rot(c, 11);
  b ^= a; b -= rot(a, 25);
  c ^= b; c -= rot(b, 16);
  a ^= c; a -= rot(c, 4);
  b ^= a; b -= rot(a, 14);
  c ^= b; c -= rot(b, 24);
  return c;
}

/// A checksummed block: bytes [begin, begin + length), its checksum in the 4 bytes after.
struct Block {
  std::size_t begin = 0;
  std::size_t length = 0;
  /// Superblock or object header (chunk): where the values damprig checks are stored
  /// (dataspace, datatype, layout, compact attributes, links); else an index or heap block.
  bool object = false;
};

/// What the mutator knows about one input: where its superblock is and its checksummed blocks.
struct Layout {
  std::size_t superblock = SIZE_MAX;  // offset of the 8-byte signature; SIZE_MAX = none found
  std::vector<Block> blocks;
};

inline bool checksum_matches(const std::uint8_t* data, std::size_t size, std::size_t begin,
                             std::size_t length) {
  if (length == 0 || begin + length + 4 > size) return false;
  std::uint32_t stored;
  std::memcpy(&stored, data + begin + length, 4);
  return lookup3(data + begin, length) == stored;
}

// Signatures of checksummed metadata (the HDF5 1.10 file format). The global heap (GCOL) and
// fractal-heap direct blocks (FHDB, unless the heap asks for it) have no checksum.
inline constexpr std::array<const char*, 17> kBlockSignatures = {
    "OHDR", "OCHK", "BTHD", "BTIN", "BTLF", "FRHP", "FHIB", "FSHD", "FSSE",
    "EAHD", "EAIB", "EASB", "EADB", "FAHD", "FADB", "SMTB", "SMLI"};

// Longest block searched for by trying every length; object headers, whose length their own
// header states, may be longer.
inline constexpr std::size_t kSearchBound = 1024;

inline Layout find_layout(const std::uint8_t* data, std::size_t size) {
  Layout out;
  for (std::size_t at = 0; at + 8 <= size; at = at == 0 ? 512 : at * 2) {
    if (std::memcmp(data + at, kSignature.data(), 8) == 0) {
      out.superblock = at;
      break;
    }
  }
  if (out.superblock != SIZE_MAX && out.superblock + 12 <= size) {
    const std::size_t sb = out.superblock;
    const int version = data[sb + 8];
    const std::size_t o = data[sb + 9];
    // Superblock v2/v3: signature, version, offset and length sizes, flags, four addresses.
    if ((version == 2 || version == 3) && checksum_matches(data, size, sb, 12 + 4 * o)) {
      out.blocks.push_back({sb, 12 + 4 * o, true});
    }
  }
  for (std::size_t p = 0; p + 6 <= size; ++p) {
    const std::uint8_t c = data[p];
    if (c != 'O' && c != 'B' && c != 'F' && c != 'E' && c != 'S') continue;
    const char* sig = nullptr;
    for (const char* s : kBlockSignatures) {
      if (std::memcmp(data + p, s, 4) == 0) sig = s;
    }
    if (sig == nullptr) continue;
    if (std::memcmp(sig, "OHDR", 4) == 0 && data[p + 4] == 2) {
      // Version 2 object header: its flags say how the size of chunk 0 is stored.
      const std::uint8_t flags = data[p + 5];
      std::size_t at = p + 6 + ((flags & 0x20) ? 16 : 0) + ((flags & 0x10) ? 4 : 0);
      const std::size_t width = std::size_t{1} << (flags & 3);
      if (at + width <= size) {
        std::uint64_t chunk = 0;
        for (std::size_t i = 0; i < width; ++i) chunk |= std::uint64_t{data[at + i]} << (8 * i);
        const std::size_t length = at + width - p + static_cast<std::size_t>(chunk);
        if (chunk < size && checksum_matches(data, size, p, length)) {
          out.blocks.push_back({p, length, true});
          p += length + 3;
          continue;
        }
      }
    }
    for (std::size_t length = 6; length <= kSearchBound && p + length + 4 <= size; ++length) {
      if (checksum_matches(data, size, p, length)) {
        const bool object = std::memcmp(sig, "OHDR", 4) == 0 || std::memcmp(sig, "OCHK", 4) == 0;
        out.blocks.push_back({p, length, object});
        p += length + 3;
        break;
      }
    }
  }
  return out;
}

inline void fix_checksums(std::uint8_t* data, std::size_t size, const Layout& layout) {
  for (const Block& b : layout.blocks) {
    if (b.begin + b.length + 4 > size) continue;
    const std::uint32_t sum = lookup3(data + b.begin, b.length);
    std::memcpy(data + b.begin + b.length, &sum, 4);
  }
}

inline std::uint64_t content_hash(const std::uint8_t* data, std::size_t size) {
  return std::hash<std::string_view>{}(
      std::string_view(reinterpret_cast<const char*>(data), size));
}

// Layouts of recent inputs: libFuzzer mutates the same unit several times in a row, and a
// mutated unit that becomes part of the corpus is mutated again later.
inline std::unordered_map<std::uint64_t, Layout>& layout_cache() {
  static std::unordered_map<std::uint64_t, Layout> cache;
  return cache;
}

inline Layout layout_of(const std::uint8_t* data, std::size_t size) {
  auto& cache = layout_cache();
  const std::uint64_t h = content_hash(data, size);
  if (auto it = cache.find(h); it != cache.end()) return it->second;
  if (cache.size() > 20000) cache.clear();
  return cache.emplace(h, find_layout(data, size)).first->second;
}

/// One mutation. `truncate_share`: the share of mutations that (also) cut the file short.
inline std::size_t mutate(std::uint8_t* data, std::size_t size, std::size_t max_size,
                          unsigned int seed, double truncate_share) {
  std::minstd_rand rng(seed);
  auto uniform = [&](std::size_t lo, std::size_t hi) {  // [lo, hi]
    return std::uniform_int_distribution<std::size_t>(lo, hi)(rng);
  };
  auto chance = [&](double p) { return std::uniform_real_distribution<double>(0, 1)(rng) < p; };
  if (size < 16) return LLVMFuzzerMutate(data, size, max_size);
  const Layout layout = layout_of(data, size);
  const std::size_t sb = layout.superblock;
  const double r = std::uniform_real_distribution<double>(0, 1)(rng);
  if (r < truncate_share * 0.5) {
    // Truncation alone: the damage of a full disk, a file-size limit, a crash while growing.
    return uniform(1, size - 1);
  }
  std::size_t new_size = size;
  bool in_place = r < 0.9;
  if (in_place) {
    std::vector<std::array<std::uint8_t, 4>> signatures(layout.blocks.size());
    for (std::size_t i = 0; i < layout.blocks.size(); ++i) {
      std::memcpy(signatures[i].data(), data + layout.blocks[i].begin, 4);
    }
    // One to four windows: most in object headers, where damprig's layout checks get their
    // values; fewer in the index and heap blocks (B-trees, fractal heaps, free space, chunk
    // indexes), whose decoders in libhdf5 1.10 fault on many crafted values; the rest anywhere
    // (raw data, the global heap of variable-length strings, unchecksummed blocks).
    std::vector<std::size_t> objects, indexes;
    for (std::size_t i = 0; i < layout.blocks.size(); ++i) {
      (layout.blocks[i].object ? objects : indexes).push_back(i);
    }
    const int windows = static_cast<int>(uniform(1, 4));
    for (int w = 0; w < windows; ++w) {
      std::size_t at;
      const double where = std::uniform_real_distribution<double>(0, 1)(rng);
      const std::vector<std::size_t>* pool =
          where < 0.6 ? &objects : where < 0.8 ? &indexes : nullptr;
      if (pool != nullptr && !pool->empty()) {
        const Block& b = layout.blocks[(*pool)[uniform(0, pool->size() - 1)]];
        at = uniform(b.begin, b.begin + b.length - 1);
      } else {
        at = uniform(0, size - 1);
      }
      const std::size_t len = std::min<std::size_t>(uniform(1, 16), size - at);
      std::array<std::uint8_t, 16> window{};
      std::memcpy(window.data(), data + at, len);
      const std::size_t got = LLVMFuzzerMutate(window.data(), len, len);
      std::memcpy(data + at, window.data(), std::min(got, len));
    }
    // Block signatures stay (mostly): a block HDF5 cannot identify is refused before decoding.
    if (chance(0.9)) {
      for (std::size_t i = 0; i < layout.blocks.size(); ++i) {
        std::memcpy(data + layout.blocks[i].begin, signatures[i].data(), 4);
      }
    }
    // Checksums written again (mostly: a wrong one must be refused too).
    if (chance(0.95)) fix_checksums(data, size, layout);
  } else {
    // Anything libFuzzer does: insertions and erasures shift offsets, so checksums may miss.
    const std::size_t skip = sb == SIZE_MAX ? 0 : sb + 8;
    if (skip < size && skip < max_size) {
      new_size = skip + LLVMFuzzerMutate(data + skip, size - skip, max_size - skip);
    }
  }
  if (sb != SIZE_MAX && sb + 8 <= new_size) std::memcpy(data + sb, kSignature.data(), 8);
  if (chance(truncate_share * 0.5)) {
    new_size = uniform(1, new_size);
  } else if (in_place) {
    // The mutated unit keeps its parent's block offsets.
    auto& cache = layout_cache();
    if (cache.size() <= 20000) cache.emplace(content_hash(data, new_size), layout);
  }
  return new_size;
}

}  // namespace fuzz_hdf5
