#pragma once
// Included FIRST by every soldier source file: the soldier must be the same bytes on every
// machine, so floating-point expressions must not be contracted into fused multiply-adds (GCC
// does that by default in C++ whenever the target has FMA, e.g. aarch64 or -march=native; clang
// within expressions). Everything after this line in the translation unit, including inline
// functions from glm and guff/base/math.h, is compiled with contraction off.
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif
