#pragma once
// The solver's hot loops are written as plain loops over lanes (`#pragma omp simd`, compiled with
// -fopenmp-simd) and built for several instruction sets at once: ARAP_SIMD_CLONES makes GCC emit an
// AVX-512, an AVX2+FMA and a baseline version and pick one at load time for the CPU it runs on, so one
// binary is portable and still fast. Sanitizer builds and other compilers get the baseline only.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__) && \
    !defined(__SANITIZE_THREAD__)
#define ARAP_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define ARAP_SIMD_CLONES
#endif
#define ARAP_INLINE inline __attribute__((always_inline))

#include <cstddef>
#include <new>
#include <vector>

namespace arap {

// Four doubles, a point or vector padded to 32 bytes (the fourth lane is 0 unless said otherwise):
// GCC's vector extension, so each function compiles it for its own instruction set (one AVX register,
// or two SSE ones in the baseline clone). The alignment is explicit because the baseline would give it
// 16 bytes while the AVX clones load it as 32-byte aligned.
typedef double Vec4 __attribute__((vector_size(32), aligned(32)));

// Arrays of Vec4: std::vector drops the alignment attribute of a template argument, so the allocator
// says it (64 bytes: a cache line).
template <class T>
struct CacheAligned {
  using value_type = T;
  CacheAligned() = default;
  template <class U>
  CacheAligned(const CacheAligned<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(64))); }
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t(64)); }
  bool operator==(const CacheAligned&) const { return true; }
};
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wignored-attributes"
using Vec4Array = std::vector<Vec4, CacheAligned<Vec4>>;
#pragma GCC diagnostic pop

ARAP_INLINE double sum3(Vec4 v) { return v[0] + v[1] + v[2]; }

// Arrays larger than this are taken to leave the caches between the passes that write and read them
// (this machine when it was measured: about 26 GB/s up to 32 MB, 10 GB/s beyond; the host has
// varied since, docs/PERFORMANCE.md session 19), and get the streaming treatment: prefetches
// ahead of the factor's values, non-temporal stores of the rotations. Smaller ones are left to stay
// cached, where those cost time (10% of the solve at 44k vertices; the right-hand side 0.5 -> 0.8 ms on
// armadillo).
inline constexpr std::size_t cache_resident_bytes = std::size_t{16} << 20;

// A prefetch of p's cache line that the optimiser keeps: GCC 12 deletes __builtin_prefetch in some loops
// whose only effect it is (the rotation sweep's, measured: none of its prefetches was in the binary).
inline void prefetch(const void* p) {
#if defined(__x86_64__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(p)));
#else
  __builtin_prefetch(p);
#endif
}

// Three doubles where the fourth lane would only cost memory traffic (streamed, read-only terms).
struct Vec3 {
  double x, y, z;
};

// Four doubles at any 8-byte address.
typedef double Vec4u __attribute__((vector_size(32), aligned(8)));
ARAP_INLINE Vec4 load4(const double* p) {
  Vec4u v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}

// A rotation by its columns, unpadded (72 bytes: the local step writes one per cell and the right-hand
// side reads them back, both bound by memory traffic): R v = c0 v_x + c1 v_y + c2 v_z in three vector
// operations, column k loaded from c + 3k with the next value in its fourth lane (`column` says what the
// caller must do about it). An array of them needs one more element at its end for the last load.
struct Rotation {
  double c[9];  // column-major
  // Column k in lanes 0-2; lane 3 holds whatever follows (the next column's first value).
  Vec4 column(int k) const { return load4(c + 3 * k); }
};

}  // namespace arap
