// SHA-256 (FIPS 180-4), for the manifests' digests of decoded voxels and of vector files: the
// digest third-party decoders compare against, so it must be the standard one, not a v4d hash.
#ifndef CONFORMANCE_SHA256_H_
#define CONFORMANCE_SHA256_H_

#include <array>
#include <cstdint>
#include <span>
#include <string>

namespace conformance {

class Sha256 {
 public:
  Sha256();
  void update(std::span<const uint8_t> data);
  std::array<uint8_t, 32> finish();  // the digest; the object is then spent

 private:
  void compress(const uint8_t* block);
  std::array<uint32_t, 8> h_;
  std::array<uint8_t, 64> buffer_{};
  size_t buffered_ = 0;
  uint64_t length_ = 0;  // bytes so far
};

// Lower-case hex of the digest of `data`.
std::string sha256_hex(std::span<const uint8_t> data);

}  // namespace conformance

#endif  // CONFORMANCE_SHA256_H_
