// Scalar interval operations with outward rounding: cuik's interval arithmetic, once.
// The tape and the search call them; vector_ops.hpp loops them over arrays for
// cuik/core/interval.py, the front ends' vectorised arithmetic.
//
// Every function here is a line-by-line port of the numba kernel it replaced (and so of
// the numpy reference, tests/helpers/reference_interval.py): the same formulas, in the same order,
// the same `nextafter` roundings, the same NaN rules for min and max. The build keeps
// IEEE 754 semantics (no -ffast-math, -ffp-contract=off: see CMakeLists.txt), so that
//
//   * `+ - * /` and `sqrt` are correctly rounded, as in numpy, and results built from
//     them alone are bit-identical to the numpy reference;
//   * expressions such as `b + 0.0` (which turns -0 into +0) and `(|x| + 2^52) - 2^52`
//     (round to an integer) are evaluated as written, never simplified;
//   * the transcendental functions come from the C library (the same as numba's), with
//     the margin KERNEL_ULPS = 2 TRANS_ULPS + 1 that makes their enclosures contain
//     numpy's (see cuik/core/kernel_ops.py).
//
// An interval is a pair (lo, hi); empty is lo > hi (or a NaN bound), never an exception.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>

namespace cuik {

using I2 = std::pair<double, double>;

struct I4 {
    double a, b, c, d;
};

constexpr double INF = std::numeric_limits<double>::infinity();
constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
constexpr double MAX = 1.7976931348623157e308;

// -- the margins (cuik.core.kernel_ops holds the same values; check_constants compares) --
constexpr int TRANS_ULPS = 4;
constexpr int LIBM_ULPS = 1;
constexpr int KERNEL_ULPS = 2 * TRANS_ULPS + LIBM_ULPS;
constexpr double EPS52 = 0x1p-52;
constexpr double REL_K = (KERNEL_ULPS + 1) * EPS52;    // (K+1) 2^-52
constexpr double TINY_K = KERNEL_ULPS * 0x1p-1074;  // K 2^-1074
constexpr double TRIG_ABS = 0x1p-60;
constexpr double REL_ROOT = 0x1p-42;  // twice interval._REL_ROOT
constexpr double REL_PERIOD = 0x1p-44;
constexpr double ABS_PERIOD = 0x1p-40;
constexpr double PI_LO = 3.1415926535897927, PI_HI = 3.1415926535897936;
constexpr double TWO_PI_LO = 6.283185307179585, TWO_PI_HI = 6.283185307179587;
constexpr double HALF_PI_LO = 1.5707963267948963, HALF_PI_HI = 1.5707963267948968;
constexpr double FOUR_PI_LO = 12.56637061435917, FOUR_PI_HI = 12.566370614359174;
constexpr double INV_PI = 0.3183098861837907;
constexpr double INV_TWO_PI = 0.15915494309189535;
constexpr double Y_MIN = -3.0, Y_MAX = 12.5;

// -- numpy's elementary semantics on scalars --------------------------------------------

inline bool isnan_(double x) { return x != x; }

//! np.maximum: NaN propagates (the first NaN operand); on a tie the second operand.
inline double nmax(double a, double b) {
    if (a != a) return a;
    if (b != b) return b;
    return a > b ? a : b;
}

//! np.minimum: NaN propagates; on a tie the second operand.
inline double nmin(double a, double b) {
    if (a != a) return a;
    if (b != b) return b;
    return a < b ? a : b;
}

//! np.fmax: a NaN operand is ignored.
inline double fmax_(double a, double b) {
    if (a != a) return b;
    if (b != b) return a;
    return a > b ? a : b;
}

//! np.fmin: a NaN operand is ignored.
inline double fmin_(double a, double b) {
    if (a != a) return b;
    if (b != b) return a;
    return a < b ? a : b;
}

//! Python's max(a, b) on floats (b if b > a, else a), as numba compiles it.
inline double pymax(double a, double b) { return b > a ? b : a; }

inline int64_t bits(double x) {
    int64_t b;
    std::memcpy(&b, &x, sizeof b);
    return b;
}

inline double from_bits(int64_t b) {
    double x;
    std::memcpy(&x, &b, sizeof x);
    return x;
}

//! down(x) = nextafter(x, -inf), inline: one step of the IEEE bits; +-0 -> -2^-1074;
//! -inf and NaN stay.
inline double dn(double x) {
    if (x != x || x == -INF) return x;
    if (x == 0.0) return -0x1p-1074;
    return from_bits(bits(x) + (x > 0 ? -1 : 1));
}

//! up(x) = nextafter(x, +inf) (mirror of dn).
inline double up(double x) {
    if (x != x || x == INF) return x;
    if (x == 0.0) return 0x1p-1074;
    return from_bits(bits(x) + (x > 0 ? 1 : -1));
}

//! fmax(x, -inf): a NaN lower bound becomes -inf.
inline double lofix(double x) { return x != x ? -INF : x; }
//! fmin(x, +inf): a NaN upper bound becomes +inf.
inline double hifix(double x) { return x != x ? INF : x; }

//! min(x, MAX) - (|x| (K+1) 2^-52 + K 2^-1074): the lower bound of a transcendental value.
inline double down_k(double x) {
    x = nmin(x, MAX);
    return x - (std::fabs(x) * REL_K + TINY_K);
}

//! max(x, -MAX) + (|x| (K+1) 2^-52 + K 2^-1074).
inline double up_k(double x) {
    x = nmax(x, -MAX);
    return x + (std::fabs(x) * REL_K + TINY_K);
}

// -- forward operations -------------------------------------------------------------------

//! [a] + [b] = [down(a_lo + b_lo), up(a_hi + b_hi)], NaN bounds to -+inf.
inline I2 add(double alo, double ahi, double blo, double bhi) {
    return {lofix(dn(alo + blo)), hifix(up(ahi + bhi))};
}

//! [a] - [b] = [down(a_lo - b_hi), up(a_hi - b_lo)].
inline I2 sub(double alo, double ahi, double blo, double bhi) {
    return {lofix(dn(alo - bhi)), hifix(up(ahi - blo))};
}

//! [a][b] = [down(fmin P), up(fmax P)], P the four endpoint products (a NaN 0*inf skipped).
inline I2 mul(double alo, double ahi, double blo, double bhi) {
    double p1 = alo * blo, p2 = alo * bhi, p3 = ahi * blo, p4 = ahi * bhi;
    double lo = fmin_(fmin_(p1, p2), fmin_(p3, p4));
    double hi = fmax_(fmax_(p1, p2), fmax_(p3, p4));
    return {lofix(dn(lo)), hifix(up(hi))};
}

//! [a] / [b]: endpoint quotients with b_lo + 0 = +0, -(0 - b_hi) = -0 (one-sided limits);
//! the whole line where 0 in int [b]; empty where [b] = [0, 0].
inline I2 div(double alo, double ahi, double blo, double bhi) {
    double bl = blo + 0.0;
    double bh = -(0.0 - bhi);
    double q1 = alo / bl, q2 = alo / bh, q3 = ahi / bl, q4 = ahi / bh;
    double lo = dn(fmin_(fmin_(q1, q2), fmin_(q3, q4)));
    double hi = up(fmax_(fmax_(q1, q2), fmax_(q3, q4)));
    if (blo < 0 && bhi > 0) return {-INF, INF};
    if (blo == 0 && bhi == 0) return {INF, -INF};
    return {lofix(lo), hifix(hi)};
}

inline I2 neg(double lo, double hi) { return {-hi, -lo}; }

//! c[x] = [down(c x_lo), up(c x_hi)] (ends swapped for c < 0; [0, 0] for c = 0).
inline I2 scale(double c, double lo, double hi) {
    if (c == 0.0) return {0.0, 0.0};
    double a = c * lo, b = c * hi;
    if (c < 0) std::swap(a, b);
    return {dn(a), up(b)};
}

//! [x]^2 = [max(down(d^2), 0), up(m^2)], d = max(x_lo, 0) - min(x_hi, 0), m = max(-x_lo, x_hi).
inline I2 sqr(double lo, double hi) {
    double d = nmax(lo, 0.0) - nmin(hi, 0.0);
    double m = nmax(-lo, hi);
    return {nmax(dn(d * d), 0.0), up(m * m)};
}

inline I2 pow_pos(double lo, double hi, int64_t n) {
    if (n == 1) return {lo, hi};
    if (n == 2) return sqr(lo, hi);
    double e = static_cast<double>(n);
    if (n % 2 == 1) return {down_k(std::pow(lo, e)), up_k(std::pow(hi, e))};
    double d = nmax(lo, 0.0) - nmin(hi, 0.0);
    double m = nmax(-lo, hi);
    return {nmax(down_k(std::pow(d, e)), 0.0), up_k(std::pow(m, e))};
}

//! [x]^n, n an integer: [1, 1] (n = 0), the endpoint powers with the margin, 1/[x]^|n| (n < 0).
inline I2 pow_int(double lo, double hi, int64_t n) {
    if (n == 0) return {1.0, 1.0};
    if (n < 0) {
        I2 p = pow_pos(lo, hi, -n);
        return div(1.0, 1.0, p.first, p.second);
    }
    return pow_pos(lo, hi, n);
}

//! sqrt[x] = [max(down sqrt max(x_lo, 0), 0), up sqrt x_hi]; empty where x_hi < 0.
inline I2 sqrt_(double lo, double hi) {
    double a = std::sqrt(nmax(lo, 0.0));
    double b = std::sqrt(hi);
    if (hi < 0) return {INF, -INF};
    return {nmax(dn(a), 0.0), up(b)};
}

inline I2 exp_(double lo, double hi) { return {nmax(down_k(std::exp(lo)), 0.0), up_k(std::exp(hi))}; }

//! log[x] = [down_K log max(x_lo, 0), up_K log x_hi]; empty where x_hi <= 0 (or NaN).
inline I2 log_(double lo, double hi) {
    double a = std::log(nmax(lo, 0.0));
    double b = std::log(hi);
    if (!(hi > 0)) return {INF, -INF};
    return {down_k(a), up_k(b)};
}

inline I2 abs_(double lo, double hi) { return {nmax(lo, 0.0) - nmin(hi, 0.0), nmax(-lo, hi)}; }

//! May [u] (a computed x s) hold shift + k, k an integer: floor(u_hi') >= ceil(u_lo') on
//! [u] - shift widened by |u| 2^-44 + 2^-40 (conservative).
inline bool may_hold(double ulo, double uhi, double shift) {
    if (shift != 0.0) {
        ulo = ulo - shift;
        uhi = uhi - shift;
    }
    ulo = ulo - (std::fabs(ulo) * REL_PERIOD + ABS_PERIOD);
    uhi = uhi + (std::fabs(uhi) * REL_PERIOD + ABS_PERIOD);
    return std::floor(uhi) >= std::ceil(ulo);
}

inline I2 trig_round(double a, double b) {
    double rlo = nmin(a, b), rhi = nmax(a, b);
    return {rlo - (std::fabs(rlo) * REL_K + TRIG_ABS), rhi + (std::fabs(rhi) * REL_K + TRIG_ABS)};
}

//! cos[x]: the widened endpoint values clamped to [-1, 1]; 1 where x/2pi may hold an
//! integer, -1 where it may hold an integer + 1/2.
inline I2 cos_(double lo, double hi) {
    I2 r = trig_round(std::cos(lo), std::cos(hi));
    double ulo = lo * INV_TWO_PI, uhi = hi * INV_TWO_PI;
    double rhi = may_hold(ulo, uhi, 0.0) ? 1.0 : nmin(r.second, 1.0);
    double rlo = may_hold(ulo, uhi, 0.5) ? -1.0 : nmax(r.first, -1.0);
    return {rlo, rhi};
}

//! sin[x]: maxima at x/2pi in 1/4 + Z, minima at -1/4 + Z.
inline I2 sin_(double lo, double hi) {
    I2 r = trig_round(std::sin(lo), std::sin(hi));
    double ulo = lo * INV_TWO_PI, uhi = hi * INV_TWO_PI;
    double rhi = may_hold(ulo, uhi, 0.25) ? 1.0 : nmin(r.second, 1.0);
    double rlo = may_hold(ulo, uhi, -0.25) ? -1.0 : nmax(r.first, -1.0);
    return {rlo, rhi};
}

inline bool tan_pole(double lo, double hi) { return may_hold(lo * INV_PI, hi * INV_PI, 0.5); }

//! tan[x] = [down_K tan x_lo - 2^-60, up_K tan x_hi + 2^-60]; the whole line near a pole.
inline I2 tan_(double lo, double hi) {
    double a = std::tan(lo), b = std::tan(hi);
    if (tan_pole(lo, hi)) return {-INF, INF};
    return {down_k(a) - TRIG_ABS, up_k(b) + TRIG_ABS};
}

// -- backward projections: the narrowed arguments of z = f(x[, y]) ------------------------

inline I4 bwd_add(double zlo, double zhi, double xlo, double xhi, double ylo, double yhi) {
    I2 t = sub(zlo, zhi, ylo, yhi);
    double nxlo = nmax(xlo, t.first), nxhi = nmin(xhi, t.second);
    t = sub(zlo, zhi, nxlo, nxhi);
    return {nxlo, nxhi, nmax(ylo, t.first), nmin(yhi, t.second)};
}

inline I4 bwd_sub(double zlo, double zhi, double xlo, double xhi, double ylo, double yhi) {
    I2 t = add(zlo, zhi, ylo, yhi);
    double nxlo = nmax(xlo, t.first), nxhi = nmin(xhi, t.second);
    t = sub(nxlo, nxhi, zlo, zhi);
    return {nxlo, nxhi, nmax(ylo, t.first), nmin(yhi, t.second)};
}

//! {x | exists y in [y], x y in [z]} (hull): endpoint quotients with signed zeros as in div,
//! NaN-propagating min/max (a NaN means the whole line), the whole line where 0 in int [y].
inline I2 rel_div(double zlo, double zhi, double ylo, double yhi) {
    double yl = (ylo < 0 && yhi > 0) ? NaN : ylo + 0.0;
    double yh = -(0.0 - yhi);
    double q1 = zlo / yl, q2 = zlo / yh, q3 = zhi / yl, q4 = zhi / yh;
    double lo = nmin(nmin(q1, q2), nmin(q3, q4));
    double hi = nmax(nmax(q1, q2), nmax(q3, q4));
    return {lofix(dn(lo)), hifix(up(hi))};
}

inline I4 bwd_mul(double zlo, double zhi, double xlo, double xhi, double ylo, double yhi) {
    I2 q = rel_div(zlo, zhi, ylo, yhi);
    double nxlo = nmax(xlo, q.first), nxhi = nmin(xhi, q.second);
    q = rel_div(zlo, zhi, nxlo, nxhi);
    return {nxlo, nxhi, nmax(ylo, q.first), nmin(yhi, q.second)};
}

inline I4 bwd_div(double zlo, double zhi, double xlo, double xhi, double ylo, double yhi) {
    I2 t = mul(zlo, zhi, ylo, yhi);
    double nxlo = nmax(xlo, t.first), nxhi = nmin(xhi, t.second);
    I2 q = rel_div(nxlo, nxhi, zlo, zhi);
    return {nxlo, nxhi, nmax(ylo, q.first), nmin(yhi, q.second)};
}

inline I2 bwd_scale(double c, double zlo, double zhi, double xlo, double xhi) {
    if (c == 0) return {xlo, xhi};
    double a = zlo / c, b = zhi / c;
    if (c < 0) std::swap(a, b);
    return {nmax(xlo, dn(a)), nmin(xhi, up(b))};
}

inline I2 bwd_neg(double zlo, double zhi, double xlo, double xhi) { return {nmax(xlo, -zhi), nmin(xhi, -zlo)}; }

//! The real n-th root in floats: cbrt z (n = 3), else sign(z) |z|^fl(1/n).
inline double root(double z, int64_t n) {
    if (n == 3) return std::cbrt(z);
    double s = z != z ? NaN : (z > 0 ? 1.0 : (z < 0 ? -1.0 : 0.0));
    return s * std::pow(std::fabs(z), 1.0 / static_cast<double>(n));
}

inline double root_down(double z, int64_t n) {
    double r = nmin(root(z, n), MAX);
    return r - (std::fabs(r) * REL_ROOT + TINY_K);
}

inline double root_up(double z, int64_t n) {
    double r = nmax(root(z, n), -MAX);
    return r + (std::fabs(r) * REL_ROOT + TINY_K);
}

//! [a] u [b] (hull), an empty operand (lo > hi) ignored.
inline I2 hull(double alo, double ahi, double blo, double bhi) {
    if (alo > ahi) return {blo, bhi};
    if (blo > bhi) return {alo, ahi};
    return {nmin(alo, blo), nmax(ahi, bhi)};
}

//! x^n = z, n even: x <- x n (+-[r]), r = [max(z_lo, 0), z_hi]^(1/n); empty where z_hi < 0.
inline I2 root_hull_even(double zlo, double zhi, double xlo, double xhi, int64_t n) {
    zlo = nmax(zlo, 0.0);
    double rlo, rhi;
    if (n == 2) {
        rlo = nmax(dn(std::sqrt(zlo)), 0.0);
        rhi = up(std::sqrt(zhi));
    } else {
        rlo = nmax(root_down(zlo, n), 0.0);
        rhi = root_up(zhi, n);
    }
    if (rhi != rhi) rhi = INF;
    double plo = nmax(xlo, rlo), phi = nmin(xhi, rhi);
    double mlo = nmax(xlo, -rhi), mhi = nmin(xhi, -rlo);
    I2 h = hull(mlo, mhi, plo, phi);
    if (zhi < 0) return {INF, -INF};
    return h;
}

inline I2 bwd_sqr(double zlo, double zhi, double xlo, double xhi) { return root_hull_even(zlo, zhi, xlo, xhi, 2); }

inline I2 bwd_pow_int(double zlo, double zhi, double xlo, double xhi, int64_t n) {
    if (n == 0) return {xlo, xhi};
    if (n < 0) {
        I2 q = div(1.0, 1.0, zlo, zhi);
        zlo = q.first;
        zhi = q.second;
        n = -n;
    }
    if (n == 1) return {nmax(xlo, zlo), nmin(xhi, zhi)};
    if (n % 2 == 0) return root_hull_even(zlo, zhi, xlo, xhi, n);
    return {nmax(xlo, root_down(zlo, n)), nmin(xhi, root_up(zhi, n))};
}

inline I2 bwd_sqrt(double zlo, double zhi, double xlo, double xhi) {
    I2 s = sqr(nmax(zlo, 0.0), zhi);
    double lo = nmax(xlo, s.first), hi = nmin(xhi, s.second);
    if (zhi < 0) return {INF, -INF};
    return {lo, hi};
}

inline I2 bwd_exp(double zlo, double zhi, double xlo, double xhi) {
    I2 a = log_(zlo, zhi);
    return {nmax(xlo, a.first), nmin(xhi, a.second)};
}

inline I2 bwd_log(double zlo, double zhi, double xlo, double xhi) {
    I2 a = exp_(zlo, zhi);
    return {nmax(xlo, a.first), nmin(xhi, a.second)};
}

inline I2 bwd_abs(double zlo, double zhi, double xlo, double xhi) {
    zlo = nmax(zlo, 0.0);
    double plo = nmax(xlo, zlo), phi = nmin(xhi, zhi);
    double mlo = nmax(xlo, -zhi), mhi = nmin(xhi, -zlo);
    return hull(mlo, mhi, plo, phi);
}

//! [max(acos(min(z_hi, 1))(1 - e) - 2^-60, 0), min(acos(max(z_lo, -1))(1 + e) + 2^-60, pi+)].
inline I2 acos_enclosure(double zlo, double zhi) {
    double a = std::acos(nmin(zhi, 1.0));
    double b = std::acos(nmax(zlo, -1.0));
    return {nmax(a * (1.0 - REL_K) - TRIG_ABS, 0.0), nmin(b * (1.0 + REL_K) + TRIG_ABS, PI_HI)};
}

//! Fold the piece [p] into the hull [n] where it meets [y] (never where a bound is NaN).
inline I2 meet(double nlo, double nhi, double plo, double phi, double ylo, double yhi, bool first) {
    double clo, chi;
    if (phi >= ylo && plo <= yhi) {
        clo = plo;
        chi = phi;
    } else {
        clo = INF;
        chi = -INF;
    }
    if (first) return {clo, chi};
    return {nmin(nlo, clo), nmax(nhi, chi)};
}

//! x <- x n {x | cos(x - o) in [z]}, o in [o_lo, o_hi]: the pieces -[a], [a], 2pi - [a],
//! 2pi + [a], 4pi - [a] ([a] = acos[z]) of the period k = floor((x_lo - o_lo)/2pi).
inline I2 bwd_cos_shifted(double zlo, double zhi, double xlo, double xhi, double olo, double ohi) {
    I2 a = acos_enclosure(zlo, zhi);
    double alo = a.first, ahi = a.second;
    double slo, shi;
    if (olo == 0.0 && ohi == 0.0) {
        double k = std::floor(xlo * INV_TWO_PI);
        double p0 = k * TWO_PI_LO, p1 = k * TWO_PI_HI;
        slo = dn(nmin(p0, p1));
        shi = up(nmax(p0, p1));
    } else {
        double k = std::floor((xlo - olo) * INV_TWO_PI);
        double p0 = k * TWO_PI_LO, p1 = k * TWO_PI_HI;
        slo = dn(dn(nmin(p0, p1)) + olo);
        shi = up(up(nmax(p0, p1)) + ohi);
    }
    double ylo = dn(xlo - shi);
    double yhi = up(xhi - slo);
    I2 n = meet(0.0, 0.0, -ahi, -alo, ylo, yhi, true);
    n = meet(n.first, n.second, alo, ahi, ylo, yhi, false);
    n = meet(n.first, n.second, dn(TWO_PI_LO - ahi), up(TWO_PI_HI - alo), ylo, yhi, false);
    n = meet(n.first, n.second, dn(alo + TWO_PI_LO), up(ahi + TWO_PI_HI), ylo, yhi, false);
    n = meet(n.first, n.second, dn(FOUR_PI_LO - ahi), up(FOUR_PI_HI - alo), ylo, yhi, false);
    double nlo = nmax(n.first, ylo), nhi = nmin(n.second, yhi);
    double blo = dn(nlo + slo);
    double bhi = up(nhi + shi);
    if (ylo >= Y_MIN && yhi <= Y_MAX) return {nmax(xlo, blo), nmin(xhi, bhi)};
    return {xlo, xhi};
}

inline I2 bwd_cos(double zlo, double zhi, double xlo, double xhi) {
    return bwd_cos_shifted(zlo, zhi, xlo, xhi, 0.0, 0.0);
}

inline I2 bwd_sin(double zlo, double zhi, double xlo, double xhi) {
    return bwd_cos_shifted(zlo, zhi, xlo, xhi, HALF_PI_LO, HALF_PI_HI);
}

//! np.round(x): the nearest integer, ties to even ((|x| + 2^52) - 2^52).
inline double rint_(double x) {
    if (!(std::fabs(x) < 4503599627370496.0)) return x;
    double r = (std::fabs(x) + 4503599627370496.0) - 4503599627370496.0;
    return (x < 0 || (x == 0 && std::signbit(x))) ? -r : r;
}

//! z = tan x: x <- x n U_k (atan[z] + k pi); one branch where [x] holds no pole; the hull
//! over four branches where it may hold one and is finite and narrower than 3; else x.
inline I2 bwd_tan(double zlo, double zhi, double xlo, double xhi) {
    bool pole = tan_pole(xlo, xhi);
    double alo = down_k(std::atan(zlo)) - TRIG_ABS;
    double ahi = up_k(std::atan(zhi)) + TRIG_ABS;
    if (!pole) {
        double k = rint_(0.5 * (xlo + xhi) / PI_LO);
        I2 s = mul(k, k, PI_LO, PI_HI);
        I2 c = add(alo, ahi, s.first, s.second);
        return {nmax(xlo, c.first), nmin(xhi, c.second)};
    }
    if (!(xhi - xlo < 3.0 && std::isfinite(xlo) && std::isfinite(xhi))) return {xlo, xhi};
    double kc = std::floor(0.5 * (xlo + xhi) / PI_LO - 0.5) + 1.0;
    double plo = INF, phi = -INF;
    const double js[4] = {-1.0, 0.0, 1.0, 2.0};
    for (double j : js) {
        double kj = kc + j - 1.0;
        I2 s = mul(kj, kj, PI_LO, PI_HI);
        I2 b = add(alo, ahi, s.first, s.second);
        double qlo = nmax(xlo, b.first), qhi = nmin(xhi, b.second);
        if (qlo <= qhi) {
            plo = nmin(plo, qlo);
            phi = nmax(phi, qhi);
        }
    }
    return {plo, phi};
}

}  // namespace cuik
