#pragma once
// XCSFARM_CLONES: builds a kernel for AVX-512, AVX2 and the x86-64 baseline and lets the loader
// pick one by the CPU (GCC target_clones). The kernels vectorise across fields or models, never
// within one's own sums, and the build passes -ffp-contract=off so that no variant fuses a * b + c:
// every variant computes the same bits as the scalar code it replaces.
//
// Under the sanitizers the kernels are plain functions (their x86-64 baseline code): the ifunc
// resolvers that pick a variant may run while the dynamic loader relocates the program, before the
// sanitizer runtimes are set up. The sanitized builds thus check the baseline variant, which the
// bit-identity of all variants makes representative.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define XCSFARM_CLONES
#else
#define XCSFARM_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#endif
