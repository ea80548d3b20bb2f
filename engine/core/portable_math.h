#pragma once
/// Elementary functions with the same bits on every x86-64 machine (and any IEEE-754 one).
///
/// glibc's libm picks an implementation of sin, cos, atan2, log, pow, hypot, cbrt ... by the CPU
/// it runs on (plain SSE2, FMA, AVX2 variants). They agree to an ulp or so, not bit for bit: the
/// same input gave different GLB bytes on two 2-core machines of one build farm, and with
/// `GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA` on one machine. Every value that reaches an output
/// (generated shapes, disk and boundary placements, screen angles, the 2x2 SVD, priorities) uses
/// these instead: only +, -, *, / and sqrt, each rounded as IEEE-754 prescribes, in a fixed order
/// (the file is compiled with -ffp-contract=off, so no fused multiply-add changes a rounding).
/// Accuracy (tests/portable_math_test.cpp, against libm over wide ranges): sin, cos, log, exp2
/// within 1 ulp, atan2, hypot, log2 within 2, cbrt within 4, pow within about 4 |y| ulps; sin and
/// cos reduce their argument exactly for |x| < 2^19 pi/2.
namespace genusmap::portable {

double sin(double x);
double cos(double x);
/// The angle of (x, y) in [-pi, pi], as std::atan2 defines it (signed zeros, infinities, NaN).
double atan2(double y, double x);
/// sqrt(x^2 + y^2) without overflow or underflow on the way.
double hypot(double x, double y);
double log2(double x);
double log(double x);
/// 2^x.
double exp2(double x);
/// x^y for x > 0 (exp2(y log2 x)); x == 0 gives 0 for y > 0. NaN for x < 0.
double pow(double x, double y);
double cbrt(double x);

}  // namespace genusmap::portable
