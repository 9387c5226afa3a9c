// The tape interpreter: a program (a tape encoded as arrays) run over one box.
//
// A program, on compact slots (the tape's variables first, then one slot per instruction):
//   code[i] = (op, out, x, y)   op an opcode below, y = -1 for a unary operation
//   ipar[i] = n                 the exponent of pow
//   fpar[i] = (lo, hi)          the enclosure of const; (c, c) for scale
// (cuik.core.kernel.Program builds them from a cuik.core.tape.Tape.)
#pragma once

#include <cstdint>
#include <vector>

#include "interval.hpp"

namespace cuik {

enum Op : int64_t { CONST, NEG, SQR, POW, SQRT, EXP, LOG, SIN, COS, TAN, ABS, SCALE, ADD, SUB, MUL, DIV };

//! Evaluate the instructions c0 ... c1-1 on one box (slot values sl, sh, in place).
//! A row range of a (possibly fused) program. Returns true where a partial operation
//! (sqrt log div pow) has an empty result.
inline bool forward_box(const int64_t* code, const int64_t* ipar, const double* fpar, double* sl, double* sh,
                        int64_t c0, int64_t c1) {
    bool empty = false;
    for (int64_t i = c0; i < c1; ++i) {
        const int64_t op = code[4 * i], o = code[4 * i + 1], x = code[4 * i + 2], y = code[4 * i + 3];
        I2 r;
        switch (op) {
            case CONST: r = {fpar[2 * i], fpar[2 * i + 1]}; break;
            case ADD: r = add(sl[x], sh[x], sl[y], sh[y]); break;
            case SUB: r = sub(sl[x], sh[x], sl[y], sh[y]); break;
            case MUL: r = mul(sl[x], sh[x], sl[y], sh[y]); break;
            case DIV: r = div(sl[x], sh[x], sl[y], sh[y]); break;
            case NEG: r = neg(sl[x], sh[x]); break;
            case SCALE: r = scale(fpar[2 * i], sl[x], sh[x]); break;
            case SQR: r = sqr(sl[x], sh[x]); break;
            case POW: r = pow_int(sl[x], sh[x], ipar[i]); break;
            case SQRT: r = sqrt_(sl[x], sh[x]); break;
            case EXP: r = exp_(sl[x], sh[x]); break;
            case LOG: r = log_(sl[x], sh[x]); break;
            case SIN: r = sin_(sl[x], sh[x]); break;
            case COS: r = cos_(sl[x], sh[x]); break;
            case TAN: r = tan_(sl[x], sh[x]); break;
            default: r = abs_(sl[x], sh[x]); break;  // ABS
        }
        sl[o] = r.first;
        sh[o] = r.second;
        if ((op == SQRT || op == LOG || op == DIV || op == POW) && r.first > r.second) empty = true;
    }
    return empty;
}

//! Project every instruction c0 ... c1-1, in reverse, onto its arguments (one box, in place),
//! as Tape.backward: a binary operation leaves a constant argument alone (slot s is constant
//! when is_const[s0 + s]), and x op x intersects both projections. Returns true where some
//! slot became empty; with stop, at once (HC4 then empties the box whatever the slots hold).
inline bool backward_box(const int64_t* code, const int64_t* ipar, const double* fpar, const uint8_t* is_const,
                         double* sl, double* sh, bool stop, int64_t c0, int64_t c1, int64_t s0) {
    bool empty = false;
    for (int64_t i = c1 - 1; i >= c0; --i) {
        if (empty && stop) break;
        const int64_t op = code[4 * i], o = code[4 * i + 1], x = code[4 * i + 2], y = code[4 * i + 3];
        if (op == CONST) continue;
        const double zl = sl[o], zh = sh[o];
        if (op >= ADD) {
            I4 r;
            if (op == ADD) r = bwd_add(zl, zh, sl[x], sh[x], sl[y], sh[y]);
            else if (op == SUB) r = bwd_sub(zl, zh, sl[x], sh[x], sl[y], sh[y]);
            else if (op == MUL) r = bwd_mul(zl, zh, sl[x], sh[x], sl[y], sh[y]);
            else r = bwd_div(zl, zh, sl[x], sh[x], sl[y], sh[y]);
            if (!is_const[s0 + x]) {
                sl[x] = r.a;
                sh[x] = r.b;
                if (r.a > r.b) empty = true;
            }
            if (!is_const[s0 + y]) {
                if (x == y) {
                    sl[y] = nmax(sl[y], r.c);
                    sh[y] = nmin(sh[y], r.d);
                } else {
                    sl[y] = r.c;
                    sh[y] = r.d;
                }
                if (sl[y] > sh[y]) empty = true;
            }
            continue;
        }
        const double xl = sl[x], xh = sh[x];
        I2 r;
        switch (op) {
            case NEG: r = bwd_neg(zl, zh, xl, xh); break;
            case SCALE: r = bwd_scale(fpar[2 * i], zl, zh, xl, xh); break;
            case SQR: r = bwd_sqr(zl, zh, xl, xh); break;
            case POW: r = bwd_pow_int(zl, zh, xl, xh, ipar[i]); break;
            case SQRT: r = bwd_sqrt(zl, zh, xl, xh); break;
            case EXP: r = bwd_exp(zl, zh, xl, xh); break;
            case LOG: r = bwd_log(zl, zh, xl, xh); break;
            case SIN: r = bwd_sin(zl, zh, xl, xh); break;
            case COS: r = bwd_cos(zl, zh, xl, xh); break;
            case TAN: r = bwd_tan(zl, zh, xl, xh); break;
            default: r = bwd_abs(zl, zh, xl, xh); break;  // ABS
        }
        sl[x] = r.first;
        sh[x] = r.second;
        if (r.first > r.second) empty = true;
    }
    return empty;
}

//! A program's arrays (views): code (m, 4), ipar (m), fpar (m, 2), is_const (c),
//! var_cols (u), outputs (o), targets (o, 2).
struct ProgramView {
    const int64_t* code;
    const int64_t* ipar;
    const double* fpar;
    const uint8_t* is_const;
    const int64_t* var_cols;
    const int64_t* outputs;
    const double* targets;
};

//! HC4 of the rows c0:c1 of a program on one box blo, bhi (compact slots from s0, variables
//! var_cols[v0:v1], outputs o0:o1), in place: forward, each root in its target, backward,
//! x <- x n [x]_tape; an empty box gets [+inf, -inf] on the variables read. Returns true
//! when the box was proved empty.
inline bool hc4_box(const ProgramView& p, double* blo, double* bhi, double* sl, double* sh, int64_t c0, int64_t c1,
                    int64_t s0, int64_t v0, int64_t v1, int64_t o0, int64_t o1) {
    const int64_t u = v1 - v0;
    for (int64_t j = 0; j < u; ++j) {
        sl[j] = blo[p.var_cols[v0 + j]];
        sh[j] = bhi[p.var_cols[v0 + j]];
    }
    bool e = forward_box(p.code, p.ipar, p.fpar, sl, sh, c0, c1);
    for (int64_t k = o0; k < o1; ++k) {
        const int64_t r = p.outputs[k];
        const double rl = nmax(sl[r], p.targets[2 * k]), rh = nmin(sh[r], p.targets[2 * k + 1]);
        if (rl > rh) e = true;
        if (r < u) {
            sl[r] = nmax(sl[r], rl);
            sh[r] = nmin(sh[r], rh);
        } else {
            sl[r] = rl;
            sh[r] = rh;
        }
    }
    if (!e) e = backward_box(p.code, p.ipar, p.fpar, p.is_const, sl, sh, true, c0, c1, s0);
    for (int64_t j = 0; j < u; ++j) {
        const int64_t col = p.var_cols[v0 + j];
        if (e) {
            blo[col] = INF;
            bhi[col] = -INF;
        } else {
            blo[col] = nmax(blo[col], sl[j]);
            bhi[col] = nmin(bhi[col], sh[j]);
        }
    }
    return e;
}

}  // namespace cuik
