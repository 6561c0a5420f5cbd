// fnv.h - the 64-bit FNV-1a digest (Fowler, Noll, Vo), prtbake's one hash of bytes: scene digests (scene.h),
// the cache's keys and entry checksums (app/bake_cache.h). Not cryptographic.
#pragma once

#include <cstddef>
#include <cstdint>

namespace prt {

struct Fnv1a {
  static constexpr uint64_t kOffsetBasis = 1469598103934665603ull, kPrime = 1099511628211ull;
  uint64_t h = kOffsetBasis;
  Fnv1a() = default;
  explicit Fnv1a(uint64_t basis) : h(basis) {}
  void bytes(const void* p, size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * kPrime;
  }
  template <class T>
  void value(const T& v) {
    bytes(&v, sizeof v);
  }
};

}  // namespace prt
