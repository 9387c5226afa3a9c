// cuik.core._engine: the compiled engine, bound with nanobind.
//
// Arrays in, arrays out: every entry point takes numpy arrays (C-contiguous; the inputs
// are converted if they are not, the outputs must be, and are written in place) and
// releases the GIL while it computes, so that a deadline thread or a Dask worker's other
// threads run meanwhile. cuik/core/kernel_ops.py wraps these with the signatures that
// cuik.core.kernel calls; cuik/kinematics/se2_kernel.py wraps the SE(2) kernels.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/tuple.h>

#include <algorithm>
#include <tuple>
#include <vector>

#include "interval.hpp"
#include "search.hpp"
#include "se2.hpp"
#include "tape.hpp"
#include "vector_ops.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

template <typename T>
using In = nb::ndarray<const T, nb::c_contig, nb::device::cpu>;
template <typename T>
using Out = nb::ndarray<T, nb::c_contig, nb::device::cpu>;

template <typename T, typename A>
std::vector<T> copy_of(const A& a) {
    std::vector<T> v(a.size());
    if (a.size()) std::copy(a.data(), a.data() + a.size(), v.begin());
    return v;
}

const uint8_t* bools(const In<bool>& a) { return reinterpret_cast<const uint8_t*>(a.data()); }
uint8_t* bools(Out<bool>& a) { return reinterpret_cast<uint8_t*>(a.data()); }

int64_t rows(const In<int64_t>& code) { return code.ndim() == 2 ? static_cast<int64_t>(code.shape(0)) : 0; }

int64_t cols2(const Out<double>& a) { return a.ndim() == 2 ? static_cast<int64_t>(a.shape(1)) : 0; }

// -- whole-program entry points (cuik.core.kernel.forward, backward, contract) -----------

void forward(In<int64_t> code, In<int64_t> ipar, In<double> fpar, In<int64_t> var_cols, In<int64_t> full_index,
             In<double> lo, In<double> hi, Out<double> L, Out<double> H, Out<bool> empty) {
    const int64_t B = lo.shape(0), n = lo.ndim() == 2 ? lo.shape(1) : 0, c = full_index.size(),
                  u = var_cols.size(), m = rows(code);
    const int64_t nslots = L.shape(0);
    nb::gil_scoped_release release;
    std::fill(L.data(), L.data() + nslots * B, cuik::NaN);
    std::fill(H.data(), H.data() + nslots * B, cuik::NaN);
    std::vector<double> sl(std::max<int64_t>(c, 1)), sh(std::max<int64_t>(c, 1));
    for (int64_t b = 0; b < B; ++b) {
        for (int64_t j = 0; j < u; ++j) {
            sl[j] = lo.data()[b * n + var_cols.data()[j]];
            sh[j] = hi.data()[b * n + var_cols.data()[j]];
        }
        bools(empty)[b] = cuik::forward_box(code.data(), ipar.data(), fpar.data(), sl.data(), sh.data(), 0, m);
        for (int64_t s = 0; s < c; ++s) {
            L.data()[full_index.data()[s] * B + b] = sl[s];
            H.data()[full_index.data()[s] * B + b] = sh[s];
        }
    }
}

void backward(In<int64_t> code, In<int64_t> ipar, In<double> fpar, In<bool> is_const, In<int64_t> full_index,
              Out<double> L, Out<double> H, Out<bool> empty) {
    const int64_t B = L.ndim() == 2 ? L.shape(1) : 0, c = full_index.size(), m = rows(code);
    nb::gil_scoped_release release;
    std::vector<double> sl(std::max<int64_t>(c, 1)), sh(std::max<int64_t>(c, 1));
    for (int64_t b = 0; b < B; ++b) {
        for (int64_t s = 0; s < c; ++s) {
            sl[s] = L.data()[full_index.data()[s] * B + b];
            sh[s] = H.data()[full_index.data()[s] * B + b];
        }
        bools(empty)[b] = cuik::backward_box(code.data(), ipar.data(), fpar.data(), bools(is_const), sl.data(),
                                             sh.data(), false, 0, m, 0);
        for (int64_t s = 0; s < c; ++s) {
            L.data()[full_index.data()[s] * B + b] = sl[s];
            H.data()[full_index.data()[s] * B + b] = sh[s];
        }
    }
}

void contract(In<int64_t> code, In<int64_t> ipar, In<double> fpar, In<bool> is_const, In<int64_t> var_cols,
              In<int64_t> outputs, In<double> targets, Out<double> lo, Out<double> hi, Out<bool> empty) {
    const int64_t B = lo.shape(0), n = cols2(lo), c = is_const.size(), m = rows(code);
    const cuik::ProgramView p{code.data(), ipar.data(), fpar.data(), bools(is_const), var_cols.data(),
                              outputs.data(), targets.data()};
    nb::gil_scoped_release release;
    std::vector<double> sl(std::max<int64_t>(c, 1)), sh(std::max<int64_t>(c, 1));
    for (int64_t b = 0; b < B; ++b)
        bools(empty)[b] = cuik::hc4_box(p, lo.data() + b * n, hi.data() + b * n, sl.data(), sh.data(), 0, m, 0, 0,
                                        var_cols.size(), 0, outputs.size());
}

// -- fused programs: propagation, shaving, Newton, the search ------------------------------

cuik::Fused make_fused(In<int64_t> code, In<int64_t> ipar, In<double> fpar, In<bool> is_const, In<int64_t> var_cols,
                       In<int64_t> outputs, In<double> targets, In<int64_t> cptr, In<int64_t> sptr, In<int64_t> vptr,
                       In<int64_t> optr, In<int64_t> rptr, In<int64_t> ridx, In<int64_t> everything) {
    cuik::Fused f;
    f.code = copy_of<int64_t>(code);
    f.ipar = copy_of<int64_t>(ipar);
    f.fpar = copy_of<double>(fpar);
    f.is_const.assign(bools(is_const), bools(is_const) + is_const.size());
    f.var_cols = copy_of<int64_t>(var_cols);
    f.outputs = copy_of<int64_t>(outputs);
    f.targets = copy_of<double>(targets);
    f.cptr = copy_of<int64_t>(cptr);
    f.sptr = copy_of<int64_t>(sptr);
    f.vptr = copy_of<int64_t>(vptr);
    f.optr = copy_of<int64_t>(optr);
    f.rptr = copy_of<int64_t>(rptr);
    f.ridx = copy_of<int64_t>(ridx);
    f.everything = copy_of<int64_t>(everything);
    // the routines index these without a check: hold them to their shapes once, here
    const int64_t K = static_cast<int64_t>(f.vptr.size()) - 1;
    if (K < 0 || f.cptr.size() != f.vptr.size() || f.sptr.size() != f.vptr.size() || f.optr.size() != f.vptr.size())
        throw nb::value_error("fused program: the pointer arrays disagree");
    if (f.code.size() != 4 * f.ipar.size() || f.fpar.size() != 2 * f.ipar.size() ||
        f.targets.size() != 2 * f.outputs.size())
        throw nb::value_error("fused program: code, ipar, fpar or targets of the wrong shape");
    for (int64_t k : f.everything)
        if (k < 0 || k >= K) throw nb::value_error("fused program: a contractor out of range");
    f.finish();
    return f;
}

cuik::Forward make_forward(In<int64_t> code, In<int64_t> ipar, In<double> fpar, In<int64_t> var_cols,
                           In<int64_t> outputs) {
    cuik::Forward f;
    f.code = copy_of<int64_t>(code);
    f.ipar = copy_of<int64_t>(ipar);
    f.fpar = copy_of<double>(fpar);
    f.var_cols = copy_of<int64_t>(var_cols);
    f.outputs = copy_of<int64_t>(outputs);
    if (f.code.size() != 4 * f.ipar.size() || f.fpar.size() != 2 * f.ipar.size())
        throw nb::value_error("forward program: code, ipar or fpar of the wrong shape");
    return f;
}

int64_t propagate(const cuik::Fused& P, In<int64_t> agenda, int64_t max_steps, double ratio, Out<double> lo,
                  Out<double> hi) {
    const int64_t B = lo.shape(0), n = cols2(lo);
    for (size_t a = 0; a < agenda.size(); ++a)
        if (agenda.data()[a] < 0 || agenda.data()[a] >= P.K) throw nb::index_error("agenda: no such contractor");
    nb::gil_scoped_release release;
    cuik::Scratch S(P);
    int64_t steps = 0;
    for (int64_t b = 0; b < B; ++b)
        steps += cuik::propagate_box(P, lo.data() + b * n, hi.data() + b * n, agenda.data(), agenda.size(), max_steps,
                                     ratio, S)
                     .steps;
    return steps;
}

int64_t shave(const cuik::Fused& P, In<int64_t> cols, int64_t slices, int64_t max_steps, double ratio, Out<double> lo,
              Out<double> hi) {
    const int64_t B = lo.shape(0), n = cols2(lo);
    nb::gil_scoped_release release;
    cuik::Scratch S(P);
    cuik::Work T(n);
    int64_t steps = 0;
    for (int64_t b = 0; b < B; ++b)
        steps += cuik::shave_box(P, cols.data(), cols.size(), slices, max_steps, ratio, lo.data() + b * n,
                                 hi.data() + b * n, n, S, T)
                     .steps;
    return steps;
}

void newton(const cuik::Forward& J, const cuik::Forward& F, In<int64_t> jrow, In<int64_t> jcol, bool gauss_seidel,
            double max_cond, Out<double> lo, Out<double> hi, Out<double> jl, Out<double> jh, Out<bool> certified) {
    const int64_t B = lo.shape(0), n = cols2(lo);
    if (static_cast<int64_t>(F.outputs.size()) < n) throw nb::value_error("newton: F has fewer outputs than unknowns");
    nb::gil_scoped_release release;
    cuik::NewtonWork W(J, F, n);
    for (int64_t b = 0; b < B; ++b)
        bools(certified)[b] = cuik::newton_box(J, F, jrow.data(), jcol.data(), jrow.size(), gauss_seidel, max_cond,
                                               lo.data() + b * n, hi.data() + b * n, n, jl.data() + b * n * n,
                                               jh.data() + b * n * n, W);
}

std::tuple<int64_t, int64_t, int64_t, std::tuple<int64_t, int64_t, int64_t, int64_t>> search(
    const cuik::Fused& P, const cuik::Forward& J, const cuik::Forward& F, In<int64_t> jrow, In<int64_t> jcol,
    In<int64_t> cols, In<int64_t> free, In<double> w0, const cuik::Plan& plan, Out<double> slo, Out<double> shi,
    int64_t count, Out<double> out_lo, Out<double> out_hi, Out<bool> out_cert, Out<double> acid, Out<double> st_lo,
    Out<double> st_hi, Out<bool> st_cert, Out<bool> st_jac, Out<double> st_jl, Out<double> st_jh) {
    const int64_t cap = slo.shape(0), n = cols2(slo), sol_cap = out_lo.shape(0);
    if (plan.has_newton && static_cast<int64_t>(F.outputs.size()) < n)
        throw nb::value_error("search: F has fewer outputs than unknowns");
    if (acid.size() < 4 || static_cast<int64_t>(w0.size()) < n || count > cap)
        throw nb::value_error("search: acid, w0 or the stack of the wrong size");
    const int64_t st_cap = plan.stage ? static_cast<int64_t>(st_lo.shape(0)) : 0;
    if (plan.stage && (st_cap < 1 || cols2(st_lo) != n || static_cast<int64_t>(st_hi.size()) < st_cap * n ||
                       static_cast<int64_t>(st_cert.size()) < st_cap || static_cast<int64_t>(st_jac.size()) < st_cap ||
                       (plan.has_newton && (static_cast<int64_t>(st_jl.size()) < st_cap * n * n ||
                                            static_cast<int64_t>(st_jh.size()) < st_cap * n * n))))
        throw nb::value_error("search: the stage arrays of the wrong size");
    cuik::SearchOut o;
    {
        nb::gil_scoped_release release;
        const cuik::NewtonSide N{J, F, jrow.data(), jcol.data(), static_cast<int64_t>(jrow.size())};
        const cuik::Stage stage{st_lo.data(), st_hi.data(), bools(st_cert), bools(st_jac), st_jl.data(), st_jh.data(),
                                st_cap};
        o = cuik::search(P, N, cols.data(), cols.size(), free.data(), free.size(), w0.data(), plan, slo.data(),
                         shi.data(), count, cap, n, out_lo.data(), out_hi.data(), bools(out_cert), sol_cap,
                         acid.data(), stage);
    }
    return {o.count, o.nsol, o.nstaged, {o.stats[0], o.stats[1], o.stats[2], o.stats[3]}};
}

std::tuple<int64_t, int64_t, int64_t> branch(const cuik::Plan& plan, In<double> blo, In<double> bhi, In<bool> cert,
                                             In<bool> has_jac, In<double> jl, In<double> jh, In<bool> empty,
                                             In<bool> final_box, In<bool> settled, In<int64_t> cols,
                                             In<int64_t> settled_cols, In<int64_t> free, In<double> w0,
                                             Out<double> slo, Out<double> shi, int64_t count, Out<double> out_lo,
                                             Out<double> out_hi, Out<bool> out_cert, int64_t nsol) {
    const int64_t B = blo.ndim() == 2 ? static_cast<int64_t>(blo.shape(0)) : 0, n = cols2(slo);
    if (B && static_cast<int64_t>(blo.shape(1)) != n)
        throw nb::value_error("branch: boxes and stack of different widths");
    if (static_cast<int64_t>(bhi.size()) < B * n || static_cast<int64_t>(cert.size()) < B ||
        static_cast<int64_t>(empty.size()) < B || static_cast<int64_t>(final_box.size()) < B ||
        static_cast<int64_t>(settled.size()) < B || static_cast<int64_t>(w0.size()) < n)
        throw nb::value_error("branch: a flag array of the wrong size");
    if (count + 2 * B > static_cast<int64_t>(slo.shape(0)) || nsol + B > static_cast<int64_t>(out_lo.shape(0)))
        throw nb::value_error("branch: no room on the stack or for the solutions");
    const bool jac = static_cast<int64_t>(has_jac.size()) >= B && static_cast<int64_t>(jl.size()) >= B * n * n &&
                     static_cast<int64_t>(jh.size()) >= B * n * n && n > 0;
    int64_t bisections;
    {
        nb::gil_scoped_release release;
        bisections = cuik::branch(plan, blo.data(), bhi.data(), bools(cert), jac ? bools(has_jac) : nullptr,
                                  jac ? jl.data() : nullptr, jac ? jh.data() : nullptr, bools(empty), bools(final_box),
                                  bools(settled), B, cols.data(), cols.size(), settled_cols.data(),
                                  settled_cols.size(), free.data(), free.size(), w0.data(), n, slo.data(), shi.data(),
                                  count, out_lo.data(), out_hi.data(), bools(out_cert), nsol);
    }
    return {count, nsol, bisections};
}

// -- SE(2) ----------------------------------------------------------------------------------

void pose_suffixes(In<int64_t> kind, In<double> vlo, In<double> vhi, Out<double> tlo, Out<double> thi,
                   Out<double> xlo, Out<double> xhi, Out<double> ylo, Out<double> yhi) {
    const int64_t n = vlo.shape(0), B = vlo.ndim() == 2 ? vlo.shape(1) : 0;
    nb::gil_scoped_release release;
    cuik::se2::suffixes(kind.data(), vlo.data(), vhi.data(), n, B, tlo.data(), thi.data(), xlo.data(), xhi.data(),
                        ylo.data(), yhi.data());
}

void chain_boxes(In<int64_t> el_off, In<int64_t> el_kind, In<int64_t> el_col, In<double> box_lo, In<double> box_hi,
                 In<int64_t> node_up, In<int64_t> node_link, In<bool> node_fwd, In<int64_t> ends, In<int64_t> npad,
                 Out<double> out_lo, Out<double> out_hi) {
    nb::gil_scoped_release release;
    cuik::se2::chain_boxes(el_off.data(), el_kind.data(), el_col.data(), box_lo.data(), box_hi.data(), node_up.data(),
                           node_link.data(), bools(node_fwd), node_up.size(), ends.data(), npad.data(), ends.size(),
                           out_lo.data(), out_hi.data());
}

void sweep(In<int64_t> src, In<int64_t> dst, In<double> llo, In<double> lhi, int64_t root, In<bool> has,
           Out<double> blo, Out<double> bhi, int64_t start, int64_t stop) {
    nb::gil_scoped_release release;
    cuik::se2::sweep(src.data(), dst.data(), llo.data(), lhi.data(), root, bools(has), blo.data(), bhi.data(), start,
                     stop);
}

std::pair<double, double> P2(cuik::I2 r) { return r; }
std::tuple<double, double, double, double> T4(cuik::I4 r) { return {r.a, r.b, r.c, r.d}; }

}  // namespace

NB_MODULE(_engine, m) {
    m.doc() = "The compiled engine of cuik: interval operations, the tape, propagation, shaving, "
              "interval Newton, the search loop and the SE(2) kernels (see cuik.core.kernel_ops).";

    using D = double;
    // scalar operations, for the tests and the doctests: (lo, hi) in, (lo, hi) out
    m.def("add", [](D a, D b, D c, D d) { return P2(cuik::add(a, b, c, d)); });
    m.def("sub", [](D a, D b, D c, D d) { return P2(cuik::sub(a, b, c, d)); });
    m.def("mul", [](D a, D b, D c, D d) { return P2(cuik::mul(a, b, c, d)); });
    m.def("div", [](D a, D b, D c, D d) { return P2(cuik::div(a, b, c, d)); });
    m.def("neg", [](D a, D b) { return P2(cuik::neg(a, b)); });
    m.def("scale", [](D c, D a, D b) { return P2(cuik::scale(c, a, b)); });
    m.def("sqr", [](D a, D b) { return P2(cuik::sqr(a, b)); });
    m.def("pow_int", [](D a, D b, int64_t n) { return P2(cuik::pow_int(a, b, n)); });
    m.def("sqrt", [](D a, D b) { return P2(cuik::sqrt_(a, b)); });
    m.def("exp", [](D a, D b) { return P2(cuik::exp_(a, b)); });
    m.def("log", [](D a, D b) { return P2(cuik::log_(a, b)); });
    m.def("abs_", [](D a, D b) { return P2(cuik::abs_(a, b)); });
    m.def("sin", [](D a, D b) { return P2(cuik::sin_(a, b)); });
    m.def("cos", [](D a, D b) { return P2(cuik::cos_(a, b)); });
    m.def("tan", [](D a, D b) { return P2(cuik::tan_(a, b)); });
    m.def("bwd_add", [](D z0, D z1, D a, D b, D c, D d) { return T4(cuik::bwd_add(z0, z1, a, b, c, d)); });
    m.def("bwd_sub", [](D z0, D z1, D a, D b, D c, D d) { return T4(cuik::bwd_sub(z0, z1, a, b, c, d)); });
    m.def("bwd_mul", [](D z0, D z1, D a, D b, D c, D d) { return T4(cuik::bwd_mul(z0, z1, a, b, c, d)); });
    m.def("bwd_div", [](D z0, D z1, D a, D b, D c, D d) { return T4(cuik::bwd_div(z0, z1, a, b, c, d)); });
    m.def("bwd_neg", [](D z0, D z1, D a, D b) { return P2(cuik::bwd_neg(z0, z1, a, b)); });
    m.def("bwd_scale", [](D c, D z0, D z1, D a, D b) { return P2(cuik::bwd_scale(c, z0, z1, a, b)); });
    m.def("bwd_sqr", [](D z0, D z1, D a, D b) { return P2(cuik::bwd_sqr(z0, z1, a, b)); });
    m.def("bwd_pow_int",
          [](D z0, D z1, D a, D b, int64_t n) { return P2(cuik::bwd_pow_int(z0, z1, a, b, n)); });
    m.def("bwd_sqrt", [](D z0, D z1, D a, D b) { return P2(cuik::bwd_sqrt(z0, z1, a, b)); });
    m.def("bwd_exp", [](D z0, D z1, D a, D b) { return P2(cuik::bwd_exp(z0, z1, a, b)); });
    m.def("bwd_log", [](D z0, D z1, D a, D b) { return P2(cuik::bwd_log(z0, z1, a, b)); });
    m.def("bwd_abs", [](D z0, D z1, D a, D b) { return P2(cuik::bwd_abs(z0, z1, a, b)); });
    m.def("bwd_sin", [](D z0, D z1, D a, D b) { return P2(cuik::bwd_sin(z0, z1, a, b)); });
    m.def("bwd_cos", [](D z0, D z1, D a, D b) { return P2(cuik::bwd_cos(z0, z1, a, b)); });
    m.def("bwd_tan", [](D z0, D z1, D a, D b) { return P2(cuik::bwd_tan(z0, z1, a, b)); });
    // the same operations over arrays (vector_ops.hpp), for cuik/core/interval.py
    using cuik::vec::Vectorised;
    m.def("vec_add", &Vectorised<cuik::add>::call);
    m.def("vec_sub", &Vectorised<cuik::sub>::call);
    m.def("vec_mul", &Vectorised<cuik::mul>::call);
    m.def("vec_div", &Vectorised<cuik::div>::call);
    m.def("vec_neg", &Vectorised<cuik::neg>::call);
    m.def("vec_scale", &Vectorised<cuik::scale>::call);
    m.def("vec_sqr", &Vectorised<cuik::sqr>::call);
    m.def("vec_pow_int", &Vectorised<cuik::pow_int>::call);
    m.def("vec_sqrt", &Vectorised<cuik::sqrt_>::call);
    m.def("vec_exp", &Vectorised<cuik::exp_>::call);
    m.def("vec_log", &Vectorised<cuik::log_>::call);
    m.def("vec_abs_", &Vectorised<cuik::abs_>::call);
    m.def("vec_sin", &Vectorised<cuik::sin_>::call);
    m.def("vec_cos", &Vectorised<cuik::cos_>::call);
    m.def("vec_tan", &Vectorised<cuik::tan_>::call);
    m.def("vec_bwd_add", &Vectorised<cuik::bwd_add>::call);
    m.def("vec_bwd_sub", &Vectorised<cuik::bwd_sub>::call);
    m.def("vec_bwd_mul", &Vectorised<cuik::bwd_mul>::call);
    m.def("vec_bwd_div", &Vectorised<cuik::bwd_div>::call);
    m.def("vec_bwd_neg", &Vectorised<cuik::bwd_neg>::call);
    m.def("vec_bwd_scale", &Vectorised<cuik::bwd_scale>::call);
    m.def("vec_bwd_sqr", &Vectorised<cuik::bwd_sqr>::call);
    m.def("vec_bwd_pow_int", &Vectorised<cuik::bwd_pow_int>::call);
    m.def("vec_bwd_sqrt", &Vectorised<cuik::bwd_sqrt>::call);
    m.def("vec_bwd_exp", &Vectorised<cuik::bwd_exp>::call);
    m.def("vec_bwd_log", &Vectorised<cuik::bwd_log>::call);
    m.def("vec_bwd_abs", &Vectorised<cuik::bwd_abs>::call);
    m.def("vec_bwd_sin", &Vectorised<cuik::bwd_sin>::call);
    m.def("vec_bwd_cos", &Vectorised<cuik::bwd_cos>::call);
    m.def("vec_bwd_tan", &Vectorised<cuik::bwd_tan>::call);
    m.def("down", [](D x) { return cuik::dn(x); });
    m.def("up", [](D x) { return cuik::up(x); });

    // the margins, read by cuik.core.kernel.check_constants
    nb::dict c;
    c["TRANS_ULPS"] = cuik::TRANS_ULPS;
    c["KERNEL_ULPS"] = cuik::KERNEL_ULPS;
    c["REL_K"] = cuik::REL_K;
    c["TINY_K"] = cuik::TINY_K;
    c["TRIG_ABS"] = cuik::TRIG_ABS;
    c["REL_ROOT"] = cuik::REL_ROOT;
    c["REL_PERIOD"] = cuik::REL_PERIOD;
    c["ABS_PERIOD"] = cuik::ABS_PERIOD;
    c["PI"] = nb::make_tuple(cuik::PI_LO, cuik::PI_HI);
    c["TWO_PI"] = nb::make_tuple(cuik::TWO_PI_LO, cuik::TWO_PI_HI);
    c["HALF_PI"] = nb::make_tuple(cuik::HALF_PI_LO, cuik::HALF_PI_HI);
    c["FOUR_PI"] = nb::make_tuple(cuik::FOUR_PI_LO, cuik::FOUR_PI_HI);
    c["INV_PI"] = cuik::INV_PI;
    c["INV_TWO_PI"] = cuik::INV_TWO_PI;
    c["Y_RANGE"] = nb::make_tuple(cuik::Y_MIN, cuik::Y_MAX);
    c["MAX"] = cuik::MAX;
    c["INFLATIONS"] = cuik::INFLATIONS;
    c["TIGHT"] = cuik::TIGHT;
    c["NARROW"] = cuik::NARROW;
    c["ACID_CYCLE"] = cuik::ACID_CYCLE;
    c["ACID_LEARN"] = cuik::ACID_LEARN;
    c["ACID_GAIN"] = cuik::ACID_GAIN;
    c["SE2_TRIG_REL"] = cuik::se2::SE2_TRIG_REL;
    c["SE2_SUFFIX_TRIG_REL"] = cuik::se2::TRIG_REL;
    c["SE2_TINY"] = cuik::se2::TINY;
    c["SE2_REL_K"] = cuik::se2::REL_K5;
    c["SE2_PI"] = cuik::se2::PI;
    c["SE2_TWO_PI"] = cuik::se2::TWO_PI;
    c["SE2_FOUR_PI"] = cuik::se2::FOUR_PI;
    m.attr("CONSTANTS") = c;

    // whole programs over a batch
    m.def("forward", &forward, "code"_a, "ipar"_a, "fpar"_a, "var_cols"_a, "full_index"_a, "lo"_a, "hi"_a,
          "L"_a.noconvert(), "H"_a.noconvert(), "empty"_a.noconvert());
    m.def("backward", &backward, "code"_a, "ipar"_a, "fpar"_a, "is_const"_a, "full_index"_a, "L"_a.noconvert(),
          "H"_a.noconvert(), "empty"_a.noconvert());
    m.def("contract", &contract, "code"_a, "ipar"_a, "fpar"_a, "is_const"_a, "var_cols"_a, "outputs"_a, "targets"_a,
          "lo"_a.noconvert(), "hi"_a.noconvert(), "empty"_a.noconvert());

    nb::class_<cuik::Fused>(m, "Fused", "A propagator's HC4 programs, concatenated (cuik.core.kernel.FusedProgram).")
        .def_ro("contractors", &cuik::Fused::K);
    m.def("fused", &make_fused, "code"_a, "ipar"_a, "fpar"_a, "is_const"_a, "var_cols"_a, "outputs"_a, "targets"_a,
          "cptr"_a, "sptr"_a, "vptr"_a, "optr"_a, "rptr"_a, "ridx"_a, "everything"_a);
    nb::class_<cuik::Forward>(m, "Forward", "A forward program: the Jacobian's entries, or F.");
    m.def("forward_program", &make_forward, "code"_a, "ipar"_a, "fpar"_a, "var_cols"_a, "outputs"_a);

    nb::class_<cuik::Plan>(m, "Plan", "The strategy of a search, field by field (cuik.core.solver resolves it).")
        .def(nb::init<>())
        .def_rw("budget", &cuik::Plan::budget)
        .def_rw("slices", &cuik::Plan::slices)
        .def_rw("shave_rounds", &cuik::Plan::shave_rounds)
        .def_rw("newton_steps", &cuik::Plan::newton_steps)
        .def_rw("has_newton", &cuik::Plan::has_newton)
        .def_rw("gauss_seidel", &cuik::Plan::gauss_seidel)
        .def_rw("bisect", &cuik::Plan::bisect)
        .def_rw("max_boxes", &cuik::Plan::max_boxes)
        .def_rw("shave_method", &cuik::Plan::shave_method)
        .def_rw("ratio", &cuik::Plan::ratio)
        .def_rw("shave_gain", &cuik::Plan::shave_gain)
        .def_rw("epsilon", &cuik::Plan::epsilon)
        .def_rw("max_cond", &cuik::Plan::max_cond)
        .def_rw("split", &cuik::Plan::split)
        .def_rw("wide", &cuik::Plan::wide)
        .def_rw("resolution_ulps", &cuik::Plan::resolution_ulps)
        .def_rw("stage", &cuik::Plan::stage);

    m.def("propagate", &propagate, "fused"_a, "agenda"_a, "max_steps"_a, "ratio"_a, "lo"_a.noconvert(),
          "hi"_a.noconvert());
    m.def("shave", &shave, "fused"_a, "cols"_a, "slices"_a, "max_steps"_a, "ratio"_a, "lo"_a.noconvert(),
          "hi"_a.noconvert());
    m.def("newton", &newton, "J"_a, "F"_a, "jrow"_a, "jcol"_a, "gauss_seidel"_a, "max_cond"_a, "lo"_a.noconvert(),
          "hi"_a.noconvert(), "jl"_a.noconvert(), "jh"_a.noconvert(), "certified"_a.noconvert());
    m.def("search", &search, "fused"_a, "J"_a, "F"_a, "jrow"_a, "jcol"_a, "cols"_a, "free"_a, "w0"_a, "plan"_a,
          "stack_lo"_a.noconvert(), "stack_hi"_a.noconvert(), "count"_a, "sol_lo"_a.noconvert(),
          "sol_hi"_a.noconvert(), "sol_cert"_a.noconvert(), "acid"_a.noconvert(), "stage_lo"_a.noconvert(),
          "stage_hi"_a.noconvert(), "stage_cert"_a.noconvert(), "stage_jac"_a.noconvert(), "stage_jl"_a.noconvert(),
          "stage_jh"_a.noconvert());
    m.def("branch", &branch, "plan"_a, "lo"_a, "hi"_a, "cert"_a, "has_jac"_a, "jl"_a, "jh"_a, "empty"_a, "final"_a,
          "settled"_a, "cols"_a, "settled_cols"_a, "free"_a, "w0"_a, "stack_lo"_a.noconvert(),
          "stack_hi"_a.noconvert(), "count"_a, "sol_lo"_a.noconvert(), "sol_hi"_a.noconvert(),
          "sol_cert"_a.noconvert(), "nsol"_a);

    // SE(2)
    m.def("pose_suffixes", &pose_suffixes, "kind"_a, "vlo"_a, "vhi"_a, "tlo"_a.noconvert(), "thi"_a.noconvert(),
          "xlo"_a.noconvert(), "xhi"_a.noconvert(), "ylo"_a.noconvert(), "yhi"_a.noconvert());
    m.def("chain_boxes", &chain_boxes, "el_off"_a, "el_kind"_a, "el_col"_a, "box_lo"_a, "box_hi"_a, "node_up"_a,
          "node_link"_a, "node_fwd"_a, "ends"_a, "npad"_a, "out_lo"_a.noconvert(), "out_hi"_a.noconvert());
    m.def("sweep", &sweep, "src"_a, "dst"_a, "llo"_a, "lhi"_a, "root"_a, "has"_a, "blo"_a.noconvert(),
          "bhi"_a.noconvert(), "start"_a, "stop"_a);
    m.def("se2_rotate_trig",
          [](D xlo, D xhi, D ylo, D yhi, D tlo, D thi, D ca, D sa, D cb, D sb) { return T4(cuik::se2::rotate_trig(xlo, xhi, ylo, yhi, tlo, thi, ca, sa, cb, sb)); });
    m.def("se2_intersect_mod_2pi",
          [](D vlo, D vhi, D tlo, D thi) { return P2(cuik::se2::intersect_mod_2pi(vlo, vhi, tlo, thi)); });
    m.def("se2_iv_trig", [](D lo, D hi, D fa, D fb, D at_max, D at_min) { return P2(cuik::se2::iv_trig(lo, hi, fa, fb, at_max, at_min)); });
    m.def("se2_mcos_nsin", [](D mlo, D mhi, D nlo, D nhi, D tlo, D thi) { return P2(cuik::se2::mcos_nsin(mlo, mhi, nlo, nhi, tlo, thi)); });
}
