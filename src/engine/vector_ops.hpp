// The interval operations of interval.hpp over arrays: what cuik/core/interval.py calls.
//
// One template, Vectorised<F>, turns a scalar operation F of interval.hpp (its double
// arguments, an int64_t exponent, I2 or I4 result) into a loop over float64 arrays: every
// double argument becomes a C-contiguous array, every int64_t argument stays a scalar,
// and the result is a tuple of new arrays (two for an I2, four for an I4). So each
// operation is registered in one line (module.cpp) and computed by the very function
// the tape, the propagation and the search use: the arithmetic exists once.
//
// Shapes: the arrays are either all of one shape or of size 1 (a broadcast scalar, read
// at index 0); the results take the shape of an argument whose size is not 1 (or, all
// being of size 1, of the one with most dimensions). cuik/core/interval.py broadcasts
// other shapes before the call.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <utility>

#include "interval.hpp"

namespace cuik::vec {

namespace nb = nanobind;

using Arr = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Res = nb::ndarray<nb::numpy, double>;

//! The Python-side type of a scalar argument: a double becomes an array, an int stays.
template <typename P>
struct Arg {
    using type = P;
};
template <>
struct Arg<double> {
    using type = Arr;
};

//! How many arrays a result fills.
inline constexpr std::size_t width(const I2*) { return 2; }
inline constexpr std::size_t width(const I4*) { return 4; }

inline void put(const I2& r, double* const* o, std::size_t i) {
    o[0][i] = r.first;
    o[1][i] = r.second;
}
inline void put(const I4& r, double* const* o, std::size_t i) {
    o[0][i] = r.a;
    o[1][i] = r.b;
    o[2][i] = r.c;
    o[3][i] = r.d;
}

//! The results' shape: that of an argument whose size is not 1, else the one with most
//! dimensions.
struct Shape {
    bool set = false;
    std::size_t n = 1, ndim = 0;
    std::array<std::size_t, 8> dims{};
    void see(const Arr& a) {
        const bool a1 = a.size() == 1, r1 = n == 1;
        if (set && !(r1 && !a1) && !(r1 == a1 && a.ndim() > ndim)) return;
        if (a.ndim() > dims.size()) throw std::invalid_argument("interval arrays of more than 8 dimensions");
        set = true;
        n = a.size();
        ndim = a.ndim();
        for (std::size_t d = 0; d < ndim; ++d) dims[d] = a.shape(d);
    }
    void see(int64_t) {}
};

//! An argument read at element i: an array (its index 0 if it has size 1), or a scalar.
struct Reader {
    const double* p;
    std::size_t step;
    double operator[](std::size_t i) const { return p[i * step]; }
};
inline Reader reader(const Arr& a, std::size_t n) {
    if (a.size() != 1 && a.size() != n) throw std::invalid_argument("interval arrays of different shapes");
    return {a.data(), a.size() == 1 ? std::size_t{0} : std::size_t{1}};
}
inline int64_t reader(int64_t k, std::size_t) { return k; }
inline double at(const Reader& r, std::size_t i) { return r[i]; }
inline int64_t at(int64_t k, std::size_t) { return k; }

template <auto F>
struct Vectorised;

template <typename R, typename... P, R (*F)(P...)>
struct Vectorised<F> {
    static constexpr std::size_t K = width(static_cast<const R*>(nullptr));

    static nb::tuple call(typename Arg<P>::type... args) {
        Shape shape;
        (shape.see(args), ...);
        const std::size_t n = shape.n;

        auto readers = std::make_tuple(reader(args, n)...);
        double* block = new double[K * (n ? n : 1)];
        nb::capsule owner(block, [](void* p) noexcept { delete[] static_cast<double*>(p); });
        std::array<double*, K> out;
        for (std::size_t k = 0; k < K; ++k) out[k] = block + k * n;
        std::apply(
            [&](const auto&... r) {
                for (std::size_t i = 0; i < n; ++i) put(F(at(r, i)...), out.data(), i);
            },
            readers);

        return results(out, shape.ndim, shape.dims.data(), owner, std::make_index_sequence<K>{});
    }

    template <std::size_t... k>
    static nb::tuple results(const std::array<double*, K>& out, std::size_t ndim, const std::size_t* dims,
                             nb::capsule& owner, std::index_sequence<k...>) {
        return nb::make_tuple(Res(out[k], ndim, dims, owner)...);
    }
};

}  // namespace cuik::vec
