#include "portable_math.h"

#include <cmath>
#include <limits>

namespace genusmap::portable {

namespace {

// pi / 2 in three pieces: the first two of 33 bits, so that k times either is exact for |k| < 2^20,
// the third the rest rounded to a double.
constexpr double kPio2Hi = 1.5707963267341256;
constexpr double kPio2Mid = 6.077100506303966e-11;
constexpr double kPio2Lo = 2.0222662487959506e-21;
constexpr double kPi = 3.141592653589793, kPio2 = 1.5707963267948966, kPio4 = 0.7853981633974483;
constexpr double kPio6 = 0.5235987755982989, kTwoOverPi = 0.6366197723675814;
constexpr double kLn2 = 0.6931471805599453, kInvLn2 = 1.4426950408889634;
constexpr double kSqrt3 = 1.7320508075688772, kSqrtHalf = 0.7071067811865476;
constexpr double kTanPi12 = 0.2679491924311227;  // 2 - sqrt 3
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr double inverse_factorial(int n) {
  double f = 1;
  for (int i = 2; i <= n; ++i) f *= i;
  return 1 / f;
}

/// sin r for |r| <= pi/4 (and a little beyond): its Taylor series to r^21, in z = r^2.
double sin_kernel(double r) {
  const double z = r * r;
  double p = 0;
  for (int k = 10; k >= 1; --k) p = p * z + (k % 2 ? -1 : 1) * inverse_factorial(2 * k + 1);
  return r + r * z * p;
}

/// cos r for |r| <= pi/4: 1 - r^2/2 + the series from r^4 to r^20.
double cos_kernel(double r) {
  const double z = r * r;
  double p = 0;
  for (int k = 10; k >= 2; --k) p = p * z + (k % 2 ? -1 : 1) * inverse_factorial(2 * k);
  return 1 - (0.5 * z - z * z * p);
}

/// x = k pi/2 + r: returns r, |r| <= pi/4 up to rounding, and k mod 4 in `quadrant`.
double reduce(double x, int& quadrant) {
  const double n = std::nearbyint(x * kTwoOverPi);
  const long long k = static_cast<long long>(n);
  quadrant = int(((k % 4) + 4) % 4);
  return ((x - n * kPio2Hi) - n * kPio2Mid) - n * kPio2Lo;
}

/// atan t for 0 <= t <= 1: atan t = pi/6 + atan((sqrt3 t - 1) / (sqrt3 + t)) above tan(pi/12),
/// then the Taylor series to t^33 (|t| <= 0.268, so the next term is below 1e-19 of t).
double atan_unit(double t) {
  double offset = 0;
  if (t > kTanPi12) {
    t = (kSqrt3 * t - 1) / (kSqrt3 + t);
    offset = kPio6;
  }
  const double z = t * t;
  double p = 0;
  for (int k = 16; k >= 1; --k) p = p * z + (k % 2 ? -1.0 : 1.0) / (2 * k + 1);
  return offset + (t + t * z * p);
}

}  // namespace

double sin(double x) {
  if (!std::isfinite(x)) return kNaN;
  if (x == 0) return x;  // keeps the sign of a zero
  int quadrant = 0;
  const double r = reduce(x, quadrant);
  switch (quadrant) {
    case 0:
      return sin_kernel(r);
    case 1:
      return cos_kernel(r);
    case 2:
      return -sin_kernel(r);
    default:
      return -cos_kernel(r);
  }
}

double cos(double x) {
  if (!std::isfinite(x)) return kNaN;
  int quadrant = 0;
  const double r = reduce(x, quadrant);
  switch (quadrant) {
    case 0:
      return cos_kernel(r);
    case 1:
      return -sin_kernel(r);
    case 2:
      return -cos_kernel(r);
    default:
      return sin_kernel(r);
  }
}

double atan2(double y, double x) {
  if (std::isnan(x) || std::isnan(y)) return x + y;
  const double ax = std::abs(x), ay = std::abs(y);
  double a = 0;
  if (std::isinf(ax) && std::isinf(ay)) {
    a = std::signbit(x) ? 3 * kPio4 : kPio4;
  } else if (ay == 0 || std::isinf(ax)) {
    a = std::signbit(x) ? kPi : 0;
  } else if (std::isinf(ay) || ax == 0) {
    a = kPio2;
  } else {
    a = ay <= ax ? atan_unit(ay / ax) : kPio2 - atan_unit(ax / ay);
    if (std::signbit(x)) a = kPi - a;
  }
  return std::copysign(a, y);
}

double hypot(double x, double y) {
  const double ax = std::abs(x), ay = std::abs(y);
  if (std::isinf(ax) || std::isinf(ay)) return kInf;
  if (std::isnan(ax) || std::isnan(ay)) return kNaN;
  const double m = ax > ay ? ax : ay, n = ax > ay ? ay : ax;
  if (m == 0) return 0;
  const double r = n / m;
  return m * std::sqrt(1 + r * r);
}

namespace {

/// x = 2^e m with m in [sqrt(1/2), sqrt 2): returns ln m (2 atanh s, s = (m - 1) / (m + 1), |s| <=
/// 0.172, its series to s^25) and e. \pre x finite and positive.
double log_parts(double x, int& e) {
  double m = std::frexp(x, &e);
  if (m < kSqrtHalf) {
    m *= 2;
    --e;
  }
  const double s = (m - 1) / (m + 1), z = s * s;
  double p = 0;
  for (int k = 12; k >= 1; --k) p = p * z + 1.0 / (2 * k + 1);
  return 2 * (s + s * z * p);
}

}  // namespace

double log2(double x) {
  if (std::isnan(x) || x < 0) return kNaN;
  if (x == 0) return -kInf;
  if (std::isinf(x)) return kInf;
  int e = 0;
  const double ln_m = log_parts(x, e);
  return e + ln_m * kInvLn2;
}

double log(double x) {
  if (std::isnan(x) || x < 0) return kNaN;
  if (x == 0) return -kInf;
  if (std::isinf(x)) return kInf;
  int e = 0;
  const double ln_m = log_parts(x, e);
  return e * kLn2 + ln_m;
}

double exp2(double x) {
  if (std::isnan(x)) return x;
  if (x > 1024) return kInf;
  if (x < -1100) return 0;
  const double n = std::nearbyint(x);
  const double g = (x - n) * kLn2;  // |g| <= ln2 / 2: e^g by its series to g^16
  double p = 0;
  for (int k = 16; k >= 1; --k) p = p * g + inverse_factorial(k);
  return std::ldexp(1 + g * p, int(n));
}

double pow(double x, double y) {
  if (std::isnan(x) || std::isnan(y) || x < 0) return kNaN;
  if (y == 0 || x == 1) return 1;
  if (x == 0) return y > 0 ? 0 : kInf;
  return exp2(y * log2(x));
}

double cbrt(double x) {
  if (x == 0 || !std::isfinite(x)) return x;
  int e = 0;
  double m = std::frexp(std::abs(x), &e);  // |x| = m 2^e, m in [0.5, 1)
  const int r = ((e % 3) + 3) % 3;         // m 2^r in [0.5, 4), e - r a multiple of 3
  m = std::ldexp(m, r);
  double y = 1.2;
  for (int i = 0; i < 8; ++i) y -= (y * y * y - m) / (3 * y * y);  // Newton, from cbrt in [0.79, 1.59]
  return std::copysign(std::ldexp(y, (e - r) / 3), x);
}

}  // namespace genusmap::portable
