// Planar (SE(2)) interval kernels: the suffix products of planar chains (the planar loop
// contractor), and the pose enclosures of many paths with the sweeps of slam.enclosure.
//
// A port of the numba kernels of cuik/kinematics/se2_kernel.py: the same formulas in the
// same order as the numpy references (cuik/kinematics/se2.py, slam/enclosure.py). Sums are
// rounded outward by nextafter (a NaN bound becomes +-inf); the extremes of
// m cos t + n sin t are taken at the corners of [m] x [n], with +-hypot where [t] may hold
// the angle of the maximum or minimum.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "interval.hpp"

namespace cuik::se2 {

constexpr int64_t TX = 0, TY = 1, RZ = 2;
constexpr double EPS = 0x1p-52;
constexpr double TINY = 0x1p-1000;
//! twice cuik.kinematics.se2.TRIG_REL: the C library's cos and sin against numpy's (the
//! suffix scan of the planar loop contractor)
constexpr double TRIG_REL = 16 * EPS;
//! cuik.kinematics.se2.TRIG_REL itself: the path products keep numpy's margins
constexpr double SE2_TRIG_REL = 8 * EPS;
constexpr double REL_K5 = 5 * EPS;  // cuik.core.interval._REL_K, the margin of iv.cos, iv.sin
constexpr double PI = 3.141592653589793;
constexpr double TWO_PI = 6.283185307179586;
constexpr double FOUR_PI = 12.566370614359172;

inline double add_lo(double a, double b) { return lofix(dn(a + b)); }
inline double add_hi(double a, double b) { return hifix(up(a + b)); }
inline double sub_lo(double a, double b) { return lofix(dn(a - b)); }
inline double sub_hi(double a, double b) { return hifix(up(a - b)); }

//! cuik.core.interval.may_hold_angle on scalars: may [lo, hi] hold offset + 2k pi.
inline bool may_hold_angle(double lo, double hi, double offset) {
    if (!(std::isfinite(lo) && std::isfinite(hi))) return true;
    double ulo = (lo - offset) * INV_TWO_PI;
    double uhi = (hi - offset) * INV_TWO_PI;
    ulo = ulo - (std::fabs(ulo) * REL_PERIOD + ABS_PERIOD);
    uhi = uhi + (std::fabs(uhi) * REL_PERIOD + ABS_PERIOD);
    return std::floor(uhi) >= std::ceil(ulo);
}

//! cuik.kinematics.se2.mcos_nsin on scalars, given cos and sin of tlo and thi and the
//! relative margin rel of the end values.
inline I2 mcos_nsin_trig(double mlo, double mhi, double nlo, double nhi, double tlo, double thi, double ca,
                         double sa, double cb, double sb, double rel) {
    if (!(std::isfinite(mlo) && std::isfinite(mhi) && std::isfinite(nlo) && std::isfinite(nhi))) return {-INF, INF};
    double lo = INF, hi = -INF;
    bool first = true;
    for (int c = 0; c < 4; ++c) {
        const double m = c < 2 ? mlo : mhi;
        const double n = c % 2 == 0 ? nlo : nhi;
        const double fa = m * ca + n * sa;
        const double fb = m * cb + n * sb;
        const double err = rel * (std::fabs(m) + std::fabs(n)) + TINY;
        const double r = std::hypot(m, n) * (1.0 + 4 * EPS) + TINY;
        const double phi = std::atan2(n, m);
        double clo = nmin(fa, fb) - err;
        double chi = nmax(fa, fb) + err;
        clo = may_hold_angle(tlo, thi, phi + PI) ? -r : nmax(clo, -r);
        chi = may_hold_angle(tlo, thi, phi) ? r : nmin(chi, r);
        if (first) {
            lo = clo;
            hi = chi;
            first = false;
        } else {
            lo = nmin(lo, clo);
            hi = nmax(hi, chi);
        }
    }
    return {lo, hi};
}

inline I2 mcos_nsin(double mlo, double mhi, double nlo, double nhi, double tlo, double thi) {
    return mcos_nsin_trig(mlo, mhi, nlo, nhi, tlo, thi, std::cos(tlo), std::sin(tlo), std::cos(thi), std::sin(thi),
                          TRIG_REL);
}

//! The scan S_k = E_k S_{k+1} (cuik.kinematics.se2.pose_suffixes) over (n, B) parameters,
//! into the six (n + 1, B) arrays t, x, y (lo, hi), row n being the identity (zeros).
inline void suffixes(const int64_t* kind, const double* vlo, const double* vhi, int64_t n, int64_t B, double* tlo,
                     double* thi, double* xlo, double* xhi, double* ylo, double* yhi) {
    for (int64_t k = n - 1; k >= 0; --k) {
        const int64_t kd = kind[k];
        for (int64_t b = 0; b < B; ++b) {
            const int64_t i = k * B + b, q = (k + 1) * B + b;
            const double a = vlo[i], e = vhi[i];
            if (kd == RZ) {
                tlo[i] = add_lo(a, tlo[q]);
                thi[i] = add_hi(e, thi[q]);
                const double px = xlo[q], qx = xhi[q], py = ylo[q], qy = yhi[q];
                // R(v) (x, y): x cos v - y sin v, then y cos v + x sin v
                I2 rx = mcos_nsin(px, qx, -qy, -py, a, e);
                I2 ry = mcos_nsin(py, qy, px, qx, a, e);
                xlo[i] = rx.first;
                xhi[i] = rx.second;
                ylo[i] = ry.first;
                yhi[i] = ry.second;
            } else {
                tlo[i] = tlo[q];
                thi[i] = thi[q];
                if (kd == TX) {
                    xlo[i] = add_lo(a, xlo[q]);
                    xhi[i] = add_hi(e, xhi[q]);
                    ylo[i] = ylo[q];
                    yhi[i] = yhi[q];
                } else {
                    xlo[i] = xlo[q];
                    xhi[i] = xhi[q];
                    ylo[i] = add_lo(a, ylo[q]);
                    yhi[i] = add_hi(e, yhi[q]);
                }
            }
        }
    }
}

// -- the pose enclosures of many paths, and the sweeps (slam.enclosure) ---------------------
// The same margins as the numpy reference, not wider ones: the boxes are bit-identical to
// numpy's where the C library's cos, sin and hypot are numpy's.

//! cuik.core.interval.cos (at_max, at_min = 0, 0.5) or sin (0.25, -0.25) of [lo, hi], given
//! the values fa, fb at lo and hi.
inline I2 iv_trig(double lo, double hi, double fa, double fb, double at_max, double at_min) {
    double rlo = nmin(fa, fb), rhi = nmax(fa, fb);
    rlo = rlo - (std::fabs(rlo) * REL_K5 + TRIG_ABS);
    rhi = rhi + (std::fabs(rhi) * REL_K5 + TRIG_ABS);
    const double ulo = lo * INV_TWO_PI, uhi = hi * INV_TWO_PI;
    rhi = may_hold(ulo, uhi, at_max) ? 1.0 : nmin(rhi, 1.0);
    rlo = may_hold(ulo, uhi, at_min) ? -1.0 : nmax(rlo, -1.0);
    return {rlo, rhi};
}

//! The lower bound of cuik.kinematics.se2.prefix_sums after k terms: s - (2k EPS a + k TINY).
inline double sum_lo(double s, double a, int64_t k) {
    const double kf = static_cast<double>(k);
    const double v = s - (2.0 * kf * EPS * a + kf * TINY);
    return v != v ? -INF : v;
}

inline double sum_hi(double s, double a, int64_t k) {
    const double kf = static_cast<double>(k);
    const double v = s + (2.0 * kf * EPS * a + kf * TINY);
    return v != v ? INF : v;
}

//! (may_hold_angle(t, phi), may_hold_angle(t, phi + pi)), phi = atan2(n, m), without the
//! atan2 where the answer is clear: for [t] narrower than pi, [t] holds the direction of
//! v = (m, n) iff c1 = m (-sin t_lo) + n cos t_lo and c2 = |v| sin(t_hi - phi) are both >= 0;
//! when each is more than 1e-9 (|m| + |n|) away from 0 the margins of the tests cannot change
//! their answer.
struct Held {
    bool max, min;
};

inline Held extremes_held(double tlo, double thi, double ca, double sa, double cb, double sb, double m, double n) {
    const double scale = std::fabs(m) + std::fabs(n);
    if (std::fabs(tlo) <= 1e3 && std::fabs(thi) <= 1e3 && 0.0 <= thi - tlo && thi - tlo <= 3.0 && 1e-290 < scale &&
        scale < 1e290) {
        const double eps = 1e-9 * scale;
        const double c1 = ca * n - sa * m;
        const double c2 = sb * m - cb * n;
        if (c1 > eps && c2 > eps) return {true, false};
        if (c1 < -eps && c2 < -eps) return {false, true};
        if ((c1 < -eps || c2 < -eps) && (c1 > eps || c2 > eps)) return {false, false};
    }
    const double phi = std::atan2(n, m);
    return {may_hold_angle(tlo, thi, phi), may_hold_angle(tlo, thi, phi + PI)};
}

//! The range of m cos t + n sin t over [tlo, thi] for one corner (m, n) (r its widened hypot).
inline I2 corner_range(double m, double n, double r, double tlo, double thi, double ca, double sa, double cb,
                       double sb) {
    const double fa = m * ca + n * sa;
    const double fb = m * cb + n * sb;
    const double err = SE2_TRIG_REL * (std::fabs(m) + std::fabs(n)) + TINY;
    const Held h = extremes_held(tlo, thi, ca, sa, cb, sb, m, n);
    const double clo = h.min ? -r : nmax(nmin(fa, fb) - err, -r);
    const double chi = h.max ? r : nmin(nmax(fa, fb) + err, r);
    return {clo, chi};
}

//! cuik.kinematics.se2.rotate of [x] x [y] by [tlo, thi] (cos and sin given):
//! R(t)(x, y) = (x cos t - y sin t, y cos t + x sin t), each component over the corners of
//! [x] x [y]; the four hypot serve both (hypot is symmetric in its arguments and signs).
inline I4 rotate_trig(double xlo, double xhi, double ylo, double yhi, double tlo, double thi, double ca, double sa,
                      double cb, double sb) {
    if (!(std::isfinite(xlo) && std::isfinite(xhi) && std::isfinite(ylo) && std::isfinite(yhi)))
        return {-INF, INF, -INF, INF};
    const double w = 1.0 + 4 * EPS;
    const double r_ll = std::hypot(xlo, ylo) * w + TINY;
    const double r_lh = std::hypot(xlo, yhi) * w + TINY;
    const double r_hl = std::hypot(xhi, ylo) * w + TINY;
    const double r_hh = std::hypot(xhi, yhi) * w + TINY;
    // x: m in [x], n in -[y]; the corners (xlo, -yhi), (xlo, -ylo), (xhi, -yhi), (xhi, -ylo)
    I2 c1 = corner_range(xlo, -yhi, r_lh, tlo, thi, ca, sa, cb, sb);
    I2 c2 = corner_range(xlo, -ylo, r_ll, tlo, thi, ca, sa, cb, sb);
    I2 c3 = corner_range(xhi, -yhi, r_hh, tlo, thi, ca, sa, cb, sb);
    I2 c4 = corner_range(xhi, -ylo, r_hl, tlo, thi, ca, sa, cb, sb);
    const double rxl = nmin(nmin(nmin(c1.first, c2.first), c3.first), c4.first);
    const double rxh = nmax(nmax(nmax(c1.second, c2.second), c3.second), c4.second);
    // y: m in [y], n in [x]; the corners (ylo, xlo), (ylo, xhi), (yhi, xlo), (yhi, xhi)
    c1 = corner_range(ylo, xlo, r_ll, tlo, thi, ca, sa, cb, sb);
    c2 = corner_range(ylo, xhi, r_hl, tlo, thi, ca, sa, cb, sb);
    c3 = corner_range(yhi, xlo, r_lh, tlo, thi, ca, sa, cb, sb);
    c4 = corner_range(yhi, xhi, r_hh, tlo, thi, ca, sa, cb, sb);
    const double ryl = nmin(nmin(nmin(c1.first, c2.first), c3.first), c4.first);
    const double ryh = nmax(nmax(nmax(c1.second, c2.second), c3.second), c4.second);
    return {rxl, rxh, ryl, ryh};
}

inline I4 rotate(double xlo, double xhi, double ylo, double yhi, double a, double e) {
    return rotate_trig(xlo, xhi, ylo, yhi, a, e, std::cos(a), std::sin(a), std::cos(e), std::sin(e));
}

//! The box (x, y, theta) of the product E_0 ... E_{n-1} of one chain
//! (slam.enclosure._path_boxes_batched for one column): the pose form
//! P_n = (theta_n, t_n), theta_k = sum_{j<k} phi_j, t_n = sum_j R(theta_j) v_j, each sum rounded
//! as prefix_sums rounds it, the translation intersected with the mean value form
//! t(c) + sum_j g_j ([v_j] - c_j), c the midpoints and g_j the derivative: R(theta_j) e_x (Tx),
//! R(theta_j) e_y (Ty) or J R(theta_{j+1}) s_{j+1} (Rz), s_k the suffix translations.
struct ChainWork {
    std::vector<double> tl, th, ctl, stl, cth, sth, sxl, sxh, syl, syh;
    explicit ChainWork(size_t m)
        : tl(m), th(m), ctl(m), stl(m), cth(m), sth(m), sxl(m), sxh(m), syl(m), syh(m) {}
};

inline void chain_box(const int64_t* kind, const double* vlo, const double* vhi, int64_t n, ChainWork& W,
                      double* out_lo, double* out_hi) {
    double *tl = W.tl.data(), *th = W.th.data(), *ctl = W.ctl.data(), *stl = W.stl.data(), *cth = W.cth.data(),
           *sth = W.sth.data(), *sxl = W.sxl.data(), *sxh = W.sxh.data(), *syl = W.syl.data(), *syh = W.syh.data();
    // the suffix translations s_k, k = n..0 (s_n = 0): Tx, Ty add, Rz rotates
    sxl[n] = sxh[n] = syl[n] = syh[n] = 0.0;
    for (int64_t k = n - 1; k >= 0; --k) {
        const double a = vlo[k], e = vhi[k];
        if (kind[k] == RZ) {
            I4 r = rotate(sxl[k + 1], sxh[k + 1], syl[k + 1], syh[k + 1], a, e);
            sxl[k] = r.a;
            sxh[k] = r.b;
            syl[k] = r.c;
            syh[k] = r.d;
        } else if (kind[k] == TX) {
            sxl[k] = add_lo(a, sxl[k + 1]);
            sxh[k] = add_hi(e, sxh[k + 1]);
            syl[k] = syl[k + 1];
            syh[k] = syh[k + 1];
        } else {
            sxl[k] = sxl[k + 1];
            sxh[k] = sxh[k + 1];
            syl[k] = add_lo(a, syl[k + 1]);
            syh[k] = add_hi(e, syh[k + 1]);
        }
    }
    // the angles theta_k before every element (rows 0..n), and their cos and sin where used:
    // by the row's own term (a translation) or by the rotation before it
    double s_lo = 0.0, s_hi = 0.0, a_lo = 0.0, a_hi = 0.0;
    tl[0] = sum_lo(s_lo, a_lo, 0);
    th[0] = sum_hi(s_hi, a_hi, 0);
    for (int64_t k = 0; k < n; ++k) {
        const double d_lo = kind[k] == RZ ? vlo[k] : 0.0, d_hi = kind[k] == RZ ? vhi[k] : 0.0;
        s_lo = s_lo + d_lo;
        s_hi = s_hi + d_hi;
        a_lo = a_lo + std::fabs(d_lo);
        a_hi = a_hi + std::fabs(d_hi);
        tl[k + 1] = sum_lo(s_lo, a_lo, k + 1);
        th[k + 1] = sum_hi(s_hi, a_hi, k + 1);
    }
    for (int64_t k = 0; k <= n; ++k) {
        if ((k < n && kind[k] != RZ) || (k > 0 && kind[k - 1] == RZ)) {
            ctl[k] = std::cos(tl[k]);
            stl[k] = std::sin(tl[k]);
            cth[k] = std::cos(th[k]);
            sth[k] = std::sin(th[k]);
        }
    }
    // float sums (and sums of |lo|, |hi|) of the terms of x and y of the product (p), of the
    // product at the midpoints (q, with its own angles m) and of the mean value form's (g d)
    double pxl = 0, pxh = 0, pyl = 0, pyh = 0, apxl = 0, apxh = 0, apyl = 0, apyh = 0;
    double qxl = 0, qxh = 0, qyl = 0, qyh = 0, aqxl = 0, aqxh = 0, aqyl = 0, aqyh = 0;
    double ml = 0, mh = 0, aml = 0, amh = 0;
    double gxs_l = 0, gxs_h = 0, gys_l = 0, gys_h = 0, agxl = 0, agxh = 0, agyl = 0, agyh = 0;
    for (int64_t k = 0; k < n; ++k) {
        const double a = vlo[k], e = vhi[k];
        const double c = 0.5 * (a + e);
        const double dlo = sub_lo(a, c), dhi = sub_hi(e, c);
        double xl_, xh_, yl_, yh_, qxl_, qxh_, qyl_, qyh_, gxl, gxh, gyl, gyh, m_lo, m_hi;
        if (kind[k] == RZ) {
            xl_ = xh_ = yl_ = yh_ = 0.0;
            qxl_ = qxh_ = qyl_ = qyh_ = 0.0;
            I4 r = rotate_trig(sxl[k + 1], sxh[k + 1], syl[k + 1], syh[k + 1], tl[k + 1], th[k + 1], ctl[k + 1],
                               stl[k + 1], cth[k + 1], sth[k + 1]);
            gxl = -r.d;  // J R s = (-y, x)
            gxh = -r.c;
            gyl = r.a;
            gyh = r.b;
            m_lo = m_hi = c;
        } else {
            I2 cc = iv_trig(tl[k], th[k], ctl[k], cth[k], 0.0, 0.5);
            I2 ss = iv_trig(tl[k], th[k], stl[k], sth[k], 0.25, -0.25);
            I2 vc = mul(a, e, cc.first, cc.second);
            I2 vs = mul(a, e, ss.first, ss.second);
            const double mtl = sum_lo(ml, aml, k), mth = sum_hi(mh, amh, k);
            I2 mc = iv_trig(mtl, mth, std::cos(mtl), std::cos(mth), 0.0, 0.5);
            I2 ms = iv_trig(mtl, mth, std::sin(mtl), std::sin(mth), 0.25, -0.25);
            I2 wc = mul(c, c, mc.first, mc.second);
            I2 ws = mul(c, c, ms.first, ms.second);
            if (kind[k] == TX) {  // Tx(v): (v cos t, v sin t)
                xl_ = vc.first; xh_ = vc.second; yl_ = vs.first; yh_ = vs.second;
                qxl_ = wc.first; qxh_ = wc.second; qyl_ = ws.first; qyh_ = ws.second;
                gxl = cc.first; gxh = cc.second; gyl = ss.first; gyh = ss.second;
            } else {  // Ty(v): (-v sin t, v cos t)
                xl_ = -vs.second; xh_ = -vs.first; yl_ = vc.first; yh_ = vc.second;
                qxl_ = -ws.second; qxh_ = -ws.first; qyl_ = wc.first; qyh_ = wc.second;
                gxl = -ss.second; gxh = -ss.first; gyl = cc.first; gyh = cc.second;
            }
            m_lo = m_hi = 0.0;
        }
        pxl = pxl + xl_; pxh = pxh + xh_; pyl = pyl + yl_; pyh = pyh + yh_;
        apxl = apxl + std::fabs(xl_); apxh = apxh + std::fabs(xh_);
        apyl = apyl + std::fabs(yl_); apyh = apyh + std::fabs(yh_);
        qxl = qxl + qxl_; qxh = qxh + qxh_; qyl = qyl + qyl_; qyh = qyh + qyh_;
        aqxl = aqxl + std::fabs(qxl_); aqxh = aqxh + std::fabs(qxh_);
        aqyl = aqyl + std::fabs(qyl_); aqyh = aqyh + std::fabs(qyh_);
        ml = ml + m_lo; mh = mh + m_hi; aml = aml + std::fabs(m_lo); amh = amh + std::fabs(m_hi);
        I2 tx = mul(gxl, gxh, dlo, dhi);
        I2 ty = mul(gyl, gyh, dlo, dhi);
        gxs_l = gxs_l + tx.first; gxs_h = gxs_h + tx.second; gys_l = gys_l + ty.first; gys_h = gys_h + ty.second;
        agxl = agxl + std::fabs(tx.first); agxh = agxh + std::fabs(tx.second);
        agyl = agyl + std::fabs(ty.first); agyh = agyh + std::fabs(ty.second);
    }
    // t(c) + sum g d, then n the product's translation
    const double mvxl = add_lo(sum_lo(qxl, aqxl, n), sum_lo(gxs_l, agxl, n));
    const double mvxh = add_hi(sum_hi(qxh, aqxh, n), sum_hi(gxs_h, agxh, n));
    const double mvyl = add_lo(sum_lo(qyl, aqyl, n), sum_lo(gys_l, agyl, n));
    const double mvyh = add_hi(sum_hi(qyh, aqyh, n), sum_hi(gys_h, agyh, n));
    out_lo[0] = nmax(sum_lo(pxl, apxl, n), mvxl);
    out_lo[1] = nmax(sum_lo(pyl, apyl, n), mvyl);
    out_lo[2] = tl[n];
    out_hi[0] = nmin(sum_hi(pxh, apxh, n), mvxh);
    out_hi[1] = nmin(sum_hi(pyh, apyh, n), mvyh);
    out_hi[2] = th[n];
}

//! chain_box of every path ends[p] (a node of the forest node_up; -1 the empty path), padded
//! in front with Tx(0) to npad[p] elements; out_lo, out_hi (P, 3).
inline void chain_boxes(const int64_t* el_off, const int64_t* el_kind, const int64_t* el_col, const double* box_lo,
                        const double* box_hi, const int64_t* node_up, const int64_t* node_link, const uint8_t* node_fwd,
                        int64_t nnodes, const int64_t* ends, const int64_t* npad, int64_t P, double* out_lo,
                        double* out_hi) {
    int64_t nmax_ = 1;
    for (int64_t p = 0; p < P; ++p) nmax_ = std::max(nmax_, npad[p]);
    std::vector<int64_t> kind(nmax_, 0), stack(nnodes + 1, 0);
    std::vector<double> vlo(nmax_, 0.0), vhi(nmax_, 0.0);
    ChainWork W(nmax_ + 1);
    for (int64_t p = 0; p < P; ++p) {
        int64_t depth = 0, node = ends[p], m = 0;
        while (node >= 0) {
            stack[depth++] = node;
            m += el_off[node_link[node] + 1] - el_off[node_link[node]];
            node = node_up[node];
        }
        if (m == 0) {
            for (int i = 0; i < 3; ++i) out_lo[3 * p + i] = out_hi[3 * p + i] = 0.0;
            continue;
        }
        const int64_t n = npad[p];
        int64_t r = n - m;
        for (int64_t i = 0; i < r; ++i) {
            kind[i] = TX;
            vlo[i] = vhi[i] = 0.0;
        }
        for (int64_t i = depth - 1; i >= 0; --i) {  // from the root down
            node = stack[i];
            const int64_t a = el_off[node_link[node]], b = el_off[node_link[node] + 1];
            if (node_fwd[node]) {
                for (int64_t q = a; q < b; ++q, ++r) {
                    kind[r] = el_kind[q];
                    vlo[r] = box_lo[el_col[q]];
                    vhi[r] = box_hi[el_col[q]];
                }
            } else {  // the inverse: reversed, each E(-v)
                for (int64_t q = b - 1; q >= a; --q, ++r) {
                    kind[r] = el_kind[q];
                    vlo[r] = -box_hi[el_col[q]];
                    vhi[r] = -box_lo[el_col[q]];
                }
            }
        }
        chain_box(kind.data(), vlo.data(), vhi.data(), n, W, out_lo + 3 * p, out_hi + 3 * p);
    }
}

//! cuik.kinematics.se2.intersect_mod_2pi on scalars: [v] n ([t] + 2k pi), hull over the k
//! near the difference of the midpoints; [v] itself when that is not well defined.
inline I2 intersect_mod_2pi(double vlo, double vhi, double tlo, double thi) {
    const double k0 = std::rint((0.5 * (vlo + vhi) - 0.5 * (tlo + thi)) / TWO_PI);
    if (!(std::isfinite(k0) && (thi - tlo) < TWO_PI && (vhi - vlo) + (thi - tlo) < FOUR_PI)) return {vlo, vhi};
    double rlo = INF, rhi = -INF;
    for (int d = -2; d <= 2; ++d) {
        const double k = k0 + d;
        // shift_2pi: [t] + k [2pi], rounded outward
        const double klo = nmin(k * TWO_PI_LO, k * TWO_PI_HI), khi = nmax(k * TWO_PI_LO, k * TWO_PI_HI);
        const double slo = add_lo(tlo, dn(klo));
        const double shi = add_hi(thi, up(khi));
        const double ilo = nmax(vlo, slo), ihi = nmin(vhi, shi);
        if (ilo <= ihi) {
            rlo = nmin(rlo, ilo);
            rhi = nmax(rhi, ihi);
        }
    }
    if (rlo > rhi) return {INF, -INF};
    return {rlo, rhi};
}

//! boxes[f] <- boxes[f] n (x, y, theta) (theta modulo 2pi), unchanged when they do not meet.
inline void meet_box(double* blo, double* bhi, int64_t f, double xl, double xh, double yl, double yh, double tl,
                     double th) {
    const double lo0 = nmax(blo[3 * f], xl), hi0 = nmin(bhi[3 * f], xh);
    const double lo1 = nmax(blo[3 * f + 1], yl), hi1 = nmin(bhi[3 * f + 1], yh);
    const I2 t = intersect_mod_2pi(blo[3 * f + 2], bhi[3 * f + 2], tl, th);
    if (lo0 <= hi0 && lo1 <= hi1 && t.first <= t.second) {
        blo[3 * f] = lo0;
        blo[3 * f + 1] = lo1;
        blo[3 * f + 2] = t.first;
        bhi[3 * f] = hi0;
        bhi[3 * f + 1] = hi1;
        bhi[3 * f + 2] = t.second;
    }
}

//! One pass of the sweep of slam.enclosure.bounded_enclosures over the links start..stop-1:
//! link j from frame src[j] to dst[j] with the pose box llo[j], lhi[j]; when both frames have
//! a box, the target's becomes T n S L (unless it is root), then the source's S n T L^-1.
inline void sweep(const int64_t* src, const int64_t* dst, const double* llo, const double* lhi, int64_t root,
                  const uint8_t* has, double* blo, double* bhi, int64_t start, int64_t stop) {
    for (int64_t j = start; j < stop; ++j) {
        const int64_t s = src[j], t = dst[j];
        if (s < 0 || t < 0 || !(has[s] && has[t])) continue;
        const double lx = llo[3 * j], mx = lhi[3 * j], ly = llo[3 * j + 1], my = lhi[3 * j + 1];
        const double lt = llo[3 * j + 2], mt = lhi[3 * j + 2];
        if (t != root) {  // the target from the source: P L
            const double pt = blo[3 * s + 2], qt = bhi[3 * s + 2];
            const I4 r = rotate(lx, mx, ly, my, pt, qt);
            meet_box(blo, bhi, t, add_lo(blo[3 * s], r.a), add_hi(bhi[3 * s], r.b), add_lo(blo[3 * s + 1], r.c),
                     add_hi(bhi[3 * s + 1], r.d), add_lo(pt, lt), add_hi(qt, mt));
        }
        if (s != root) {  // the source from the (narrowed) target: P L^-1
            const double al = sub_lo(blo[3 * t + 2], mt), ah = sub_hi(bhi[3 * t + 2], lt);
            const I4 r = rotate(lx, mx, ly, my, al, ah);
            meet_box(blo, bhi, s, sub_lo(blo[3 * t], r.b), sub_hi(bhi[3 * t], r.a), sub_lo(blo[3 * t + 1], r.d),
                     sub_hi(bhi[3 * t + 1], r.c), al, ah);
        }
    }
}

}  // namespace cuik::se2
