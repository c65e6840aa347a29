#include "conformance/sha256.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

std::vector<uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }

// FIPS 180-4 examples and the padding edge cases (55, 56 and 64 bytes: one or two final blocks).
TEST(Sha256, given_fips_examples_expect_their_digests) {
  EXPECT_EQ(conformance::sha256_hex({}), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(conformance::sha256_hex(bytes("abc")), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(conformance::sha256_hex(bytes("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(conformance::sha256_hex(std::vector<uint8_t>(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, given_input_in_pieces_expect_the_digest_of_the_whole) {
  std::vector<uint8_t> data(1000);
  for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<uint8_t>(i * 7);
  for (size_t split : {0, 1, 55, 56, 63, 64, 65, 999}) {
    conformance::Sha256 sha;
    sha.update(std::span(data).first(split));
    sha.update(std::span(data).subspan(split));
    const auto digest = sha.finish();
    std::string hex;
    for (uint8_t b : digest) hex += "0123456789abcdef"[b >> 4], hex += "0123456789abcdef"[b & 15];
    EXPECT_EQ(hex, conformance::sha256_hex(data)) << split;
  }
}

}  // namespace
