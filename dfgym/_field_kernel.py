"""Compiled core of :mod:`dfgym.danger_field` (eq 1-7), one link-point pair at a time.

All arrays are C-contiguous float64 (``danger_field`` normalises them), so every kernel has
exactly one numba signature. The method is described in the docstring of ``danger_field``.
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from dfgym._jit import njit, prange

ORDERS = np.array([2, 3, 4, 5, 6, 7, 8, 10, 12, 14, 16, 20, 24, 32, 40, 48, 64])
"""Gauss-Legendre orders with precomputed nodes; a piece gets the smallest one that suffices."""
_NODES, _WEIGHTS = (np.concatenate(z) for z in zip(*(np.polynomial.legendre.leggauss(n) for n in ORDERS)))
_START = np.concatenate([[0], np.cumsum(ORDERS)])
DIGITS = 12.0
"""Order rule: n >= DIGITS / ln(rho) makes rho^(-2n), the Gauss-Legendre error for a function
analytic inside the Bernstein ellipse E_rho, at most e^(-2 DIGITS) ~ 4e-11."""
_SEMI_MIN = np.cosh(DIGITS / ORDERS)  # the rule as a least semi-major axis (rho + 1/rho) / 2
FAR_NODES = 40  # pairs needing more nodes with plain pieces or the map about sv get two maps
CHEAP_NODES = 12  # plain pieces with at most this many nodes are taken without trying the map
_MAPPED_COST = 8  # the map's extra work (complex asinh of the singularities) in nodes
_TINY = 1e-300  # floor of squared lengths and speeds before division
_STILL = (0.0,) * 11  # the moments of a link at rest: no kinetic field (eq 2), no gradient of it (note 3)
_MIN_WIDTH = 1e-6  # kinks of |v_s| (min |v_s| / |w|, in segments) narrower than this are corners
_KINK_WIDTH = 0.5  # and wider ones than this are smooth
_NEAR_KINK = 100.0  # segments: the map about sv is tried for kinks no farther than this
_SERIES = (2.0 / 3.0, -4.0 / 5.0, 6.0 / 7.0)  # (arctan x - x / (1 + x^2)) / x^3 in powers of x^2
_RADII = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0)  # ln rho tried against growth (_growth_need)
_GRADED_MIN = 16.0  # least order of graded pieces, whose integrands keep an algebraic end point
_CUBE_ROOTS = (1.0 + 0.0j, complex(-0.5, 0.75**0.5), complex(-0.5, -(0.75**0.5)))
_MAX_ZEROS = 16  # of eps + |d|^lambda in the principal sheet: all of them for lambdas up to 30


@njit(error_model="numpy")
def _semi_axis(x: complex) -> float:
    """Semi-major axis (rho + 1/rho) / 2 of the Bernstein ellipse E_rho of [-1, 1] through x."""
    return 0.5 * (math.sqrt((x.real - 1.0) ** 2 + x.imag**2) + math.sqrt((x.real + 1.0) ** 2 + x.imag**2))


@njit(error_model="numpy")
def _order(semi: float, least: float) -> int:
    """Index into ORDERS of the smallest order n >= least with n ln(rho) >= DIGITS, rho the
    Bernstein parameter of the semi-major axis ``semi`` (the largest order if none)."""
    for k in range(len(ORDERS) - 1):
        if ORDERS[k] >= least and semi >= _SEMI_MIN[k]:
            return k
    return len(ORDERS) - 1


@njit(error_model="numpy")
def _field_zeros(eps, lam1, lam3, closed, out) -> int:
    """Values of |d|^2 where eps + |d|^lambda = 0 (lambda = lambda3 + 1, and lambda1 unless
    closed): eps^(2/lambda) e^(i pi (2k + 1) 2 / lambda) for 2k + 1 <= lambda / 2, into ``out``."""
    count = 0
    for which in range(2):
        lam = lam3 + 1.0 if which == 0 else lam1
        if which == 1 and (closed or lam1 == lam3 + 1.0):
            continue
        k = 0
        while 2 * k + 1 <= 0.5 * lam and count < len(out):
            out[count] = eps ** (2.0 / lam) * cmath.exp(2j * math.pi * (2 * k + 1) / lam)
            count += 1
            k += 1
    return count


@njit(error_model="numpy")
def _singularities(zeros, n_zeros, s0, h2, l2, sv, width_v, out) -> int:
    """Complex singularities of the integrands in s (one of each conjugate pair) into ``out``:
    branch points of |d| at s0 +- i h / l, zeros of eps + |d|^lambda where |d|^2 = ``zeros``
    (``_field_zeros``), branch points of |v_s| at sv +- i width_v (unless narrower than
    _MIN_WIDTH: then a corner). Returns their number; that of |v_s| comes last."""
    length = math.sqrt(l2)
    out[0] = complex(s0, math.sqrt(h2) / length)
    count = 1
    for k in range(n_zeros):
        root = cmath.sqrt(zeros[k] - h2) / length
        out[count] = s0 + root if root.imag >= 0.0 else s0 + root.conjugate()
        count += 1
        if root.real != 0.0:  # s0 - root is the mirror image, not the conjugate
            out[count] = s0 - root.conjugate() if root.imag >= 0.0 else s0 - root
            count += 1
    if width_v >= _MIN_WIDTH:
        out[count] = complex(sv, width_v)
        count += 1
    return count


@njit(error_model="numpy")
def _nodes(pair, centre, width, t_lo, t_hi, order, sinh_map, grade):
    """Gauss-Legendre sums over one piece, s = centre + width t (or width sinh t), t in [t_lo, t_hi],
    with t graded as the cube of the node variable towards t_lo (``grade`` 1) or t_hi (-1).

    Returns the integrals over the piece of DDF_e (eq 2); alpha s^k and beta s^k, k = 0, 1, 2,
    the factors of dDDF_e/dqd = (alpha v_s + beta d)^T J_s (eq 5); and, unless lambda1 = 2 (closed
    form), SDF_e (eq 1) and f s^k with dSDF_e/dr_s = f d.
    """
    eps, lam1, lam2, lam3, closed, d02, d0u, l2, dva, dvs, uw, va2, vaw, w2 = pair
    half, mid = 0.5 * (t_hi - t_lo), 0.5 * (t_hi + t_lo)
    t_c, span = (t_lo, t_hi - t_lo) if grade > 0 else (t_hi, t_lo - t_hi)
    ddf = a0 = a1 = a2 = b0 = b1 = b2 = sdf = f0 = f1 = f2 = 0.0
    for k in range(_START[order], _START[order + 1]):
        if grade == 0:
            t, q = mid + half * _NODES[k], _WEIGHTS[k] * half
        else:
            y = 0.5 * (1.0 + _NODES[k])
            t, q = t_c + span * y * y * y, _WEIGHTS[k] * 1.5 * abs(span) * y * y
        if sinh_map:
            e = math.exp(t)
            s = centre + width * 0.5 * (e - 1.0 / e)
            q *= width * 0.5 * (e + 1.0 / e)
        else:
            s = centre + width * t
            q *= width
        dist2 = max(d02 - s * (2.0 * d0u - s * l2), 0.0)
        dv = dva + s * (dvs - s * uw)  # d . v_s
        speed2 = max(va2 + s * (2.0 * vaw + s * w2), 0.0)
        dist, speed = math.sqrt(dist2), math.sqrt(speed2)
        inv3 = 1.0 / (eps + (dist2 if lam3 == 1.0 else dist2 ** (0.5 * (lam3 + 1.0))))
        scaled = inv3 if lam2 == 2.0 else inv3 * speed ** (lam2 - 2.0)  # |v|^(lambda2-2) inv3
        ddf += q * scaled * speed * (dist * speed + dv)
        alpha = q * scaled * (lam2 * dist + (lam2 - 1.0) * dv / max(speed, _TINY))
        beta = q * scaled * speed
        a0 += alpha
        a1 += alpha * s
        a2 += alpha * s * s
        b0 += beta
        b1 += beta * s
        b2 += beta * s * s
        if not closed:
            power = dist2 ** (0.5 * lam1 - 1.0)
            sdf_e = 1.0 / (eps + power * dist2)
            sdf += q * sdf_e
            f = q * lam1 * power * sdf_e * sdf_e
            f0 += f
            f1 += f * s
            f2 += f * s * s
    return ddf, a0, a1, a2, b0, b1, b2, sdf, f0, f1, f2


@njit(error_model="numpy")
def _add(total, part):
    return (
        total[0] + part[0], total[1] + part[1], total[2] + part[2], total[3] + part[3],
        total[4] + part[4], total[5] + part[5], total[6] + part[6], total[7] + part[7],
        total[8] + part[8], total[9] + part[9], total[10] + part[10],
    )


@njit(error_model="numpy")
def _growth_need(semi: float, c: float) -> float:
    """Least order for a function analytic inside the Bernstein ellipse of semi-axis ``semi``
    that grows like e^(c x): on E_rho (ln rho = r) it is e^(c (cosh r - 1)) times its size on
    [-1, 1], so n = min over r of (DIGITS + c (cosh r - 1) / 2) / r, r up to acosh(semi)."""
    r_max = math.acosh(semi) if semi < 1e300 else np.inf
    need = (DIGITS + 0.5 * c * (semi - 1.0)) / r_max if r_max < np.inf else np.inf
    for r in _RADII:
        if r < r_max:
            need = min(need, (DIGITS + 0.5 * c * (math.cosh(r) - 1.0)) / r)
    return need


@njit(error_model="numpy")
def _piece_order(taus, count, t_lo, t_hi, grade, growth) -> int:
    """Index into ORDERS for a piece [t_lo, t_hi] (graded as in ``_nodes``) whose integrand is
    singular at ``taus`` and, for a sinh map (``growth`` > 0), at i pi - taus and grows up to
    like e^(growth |t|)."""
    mirror = growth > 0.0
    c = 0.5 * growth * (t_hi - t_lo)
    semi = np.inf
    if grade == 0:
        half, mid = 0.5 * (t_hi - t_lo), 0.5 * (t_hi + t_lo)
        for i in range(count):
            semi = min(semi, _semi_axis((taus[i] - mid) / half))
            if mirror:  # |Im(i pi - tau)| / half bounds that ellipse from below
                y = (math.pi - taus[i].imag) / half
                semi = min(semi, math.sqrt(y * y + 1.0))
        return _order(semi, _growth_need(semi, c) if mirror else 0.0)
    t_c, span = (t_lo, t_hi - t_lo) if grade > 0 else (t_hi, t_lo - t_hi)
    for i in range(count):
        for k in range(2 if mirror else 1):
            tau = taus[i] if k == 0 else complex(-taus[i].real, math.pi - taus[i].imag)
            root = cmath.exp(cmath.log((tau - t_c) / span) / 3.0)  # the node variable is a cube root
            for unit in _CUBE_ROOTS:
                semi = min(semi, _semi_axis(2.0 * root * unit - 1.0))
    return _order(semi, max(_growth_need(np.inf, c) if mirror else 0.0, _GRADED_MIN))


@njit(error_model="numpy")
def _map_taus(sing, count, centre, width, taus):
    """The singularities s* in the variable t of the map s = centre + width sinh t."""
    for i in range(count):
        taus[i] = cmath.asinh((sing[i] - centre) / width)


@njit(error_model="numpy")
def _quadrature(pair, s0, h2, sv, width_v, sing, count, cuts, orders, grades, taus):
    """Integrals of eq 1-5 over the segment (see ``_nodes``), on pieces with error-controlled orders.

    Plain pieces in s or one sinh map about sv, whichever needs fewer nodes, if at most
    FAR_NODES; else two sinh maps about s0 and sv.
    """
    eps, lam1, lam2, lam3 = pair[0], pair[1], pair[2], pair[3]
    l2 = pair[7]
    corner = width_v < _MIN_WIDTH
    # Where |v_s| vanishes on the segment, |v_s|^(lambda2 - 2) is not smooth for non-integer
    # lambda2: the pieces that end there are graded.
    graded = corner and lam2 != math.floor(lam2) and -_MIN_WIDTH <= sv <= 1.0 + _MIN_WIDTH
    s_corner = min(max(sv, 0.0), 1.0) if graded else np.nan
    total = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    n_plain = 2 if corner and 0.0 < sv < 1.0 else 1  # plain pieces: cuts[:3], orders[:2]
    cuts[0], cuts[1], cuts[n_plain] = 0.0, sv, 1.0
    plain = 0
    for p in range(n_plain):
        grades[p] = 1 if cuts[p] == s_corner else (-1 if cuts[p + 1] == s_corner else 0)
        orders[p] = _piece_order(sing, count, cuts[p], cuts[p + 1], grades[p], 0.0)
        plain += ORDERS[orders[p]]
    # With s = sv + width_v sinh t, |v_s| ds = |w| width_v^2 cosh^2 t dt: its branch points
    # are gone for integer lambda2 (the last singularity), at t = +-i pi/2 otherwise.
    cancels = lam2 == math.floor(lam2) and not corner
    growth = lam2 + 1.0  # |v_s|^lambda2 ds grows like cosh^(lambda2 + 1) t
    n_mapped, mapped = 0, _MAPPED_COST + plain  # pieces of that map: cuts[3:], orders[2:]
    # The map about sv only for kinks within _NEAR_KINK segments: a wider or farther one (a link
    # in near translation, |w| ~ 0) needs no map, and s = sv + width_v sinh t would lose s to rounding.
    if plain > CHEAP_NODES and not corner and math.hypot(sv - 0.5, width_v) < _NEAR_KINK:
        cuts[3], cuts[5] = math.asinh(-sv / width_v), math.asinh((1.0 - sv) / width_v)
        n_mapped = 2 if cuts[3] < 0.0 < cuts[5] else 1
        cuts[4] = 0.0 if n_mapped == 2 else cuts[5]
        # A lower bound of the map's cost (its nodes plus _MAPPED_COST) from its growth alone:
        # _growth_need >= DIGITS / r + c r / 4 >= sqrt(DIGITS c) as cosh r - 1 >= r^2 / 2 (growth
        # > 0: lambda2 >= 2), and _order never falls with more singularities or a larger least
        # order. Where it reaches the plain pieces' (of at most FAR_NODES), or exceeds the single
        # map's limit, the choice below is made without the map's singularities computed.
        least = _MAPPED_COST
        for p in range(n_mapped):
            least += ORDERS[_order(np.inf, math.sqrt(DIGITS * 0.5 * growth * (cuts[4 + p] - cuts[3 + p])))]
        map_can_win = least < plain if plain <= FAR_NODES else least <= FAR_NODES + _MAPPED_COST
        if map_can_win:
            _map_taus(sing, count - 1 if cancels else count, sv, width_v, taus)
            mapped = _MAPPED_COST
            for p in range(n_mapped):
                orders[2 + p] = _piece_order(taus, count - 1 if cancels else count, cuts[3 + p], cuts[4 + p], 0, growth)
                mapped += ORDERS[orders[2 + p]]
    if plain <= min(FAR_NODES, mapped):
        for p in range(n_plain):
            total = _add(total, _nodes(pair, 0.0, 1.0, cuts[p], cuts[p + 1], orders[p], False, grades[p]))
        return total
    if mapped <= FAR_NODES + _MAPPED_COST:
        for p in range(n_mapped):
            total = _add(total, _nodes(pair, sv, width_v, cuts[3 + p], cuts[4 + p], orders[2 + p], True, 0))
        return total
    # Sinh maps about the kinks at the projection s0 and at the slowest point sv (docstring of
    # danger_field); the one whose kink (clipped to [0, 1]) comes first covers [0, split].
    lam = max(lam1, lam3 + 1.0)
    width_d = math.sqrt((h2 + eps ** (2.0 / lam)) / l2)
    s0c = min(max(s0, 0.0), 1.0)
    own_map = _MIN_WIDTH <= width_v < _KINK_WIDTH
    kink1, centre1, width1 = s0c, s0, width_d
    kink2 = min(max(sv, 0.0), 1.0) if width_v < _KINK_WIDTH else s0c
    centre2, width2 = (sv, width_v) if own_map else (s0, width_d)
    gap = s0 - centre2  # no map wider than its distance to the other kink
    width1, width2 = min(width1, math.hypot(gap, width2)), min(width2, math.hypot(gap, width1))
    if not s0c <= kink2:
        kink1, centre1, width1, kink2, centre2, width2 = kink2, centre2, width2, kink1, centre1, width1
    split = 0.5 * (kink1 + kink2)
    for start, kink, stop, centre, width in ((0.0, kink1, split, centre1, width1), (split, kink2, 1.0, centre2, width2)):
        cut = kink if start < kink < stop else 0.5 * (start + stop)  # cut at the kink, or in the middle
        n_sing = count - 1 if cancels and centre == sv and width == width_v else count
        _map_taus(sing, n_sing, centre, width, taus)
        for s_lo, s_hi in ((start, cut), (cut, stop)):
            t_lo, t_hi = math.asinh((s_lo - centre) / width), math.asinh((s_hi - centre) / width)
            if t_hi > t_lo:
                grade = 1 if s_lo == s_corner else (-1 if s_hi == s_corner else 0)
                order = _piece_order(taus, n_sing, t_lo, t_hi, grade, growth)
                total = _add(total, _nodes(pair, centre, width, t_lo, t_hi, order, True, grade))
    return total


@njit(error_model="numpy")
def _dot3(x, y) -> float:
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]


@njit(error_model="numpy")
def _static_closed_form(eps, l2, d02, d0u):
    """SDF for lambda1 = 2 (eq 1 integrated in closed form) and the coefficients of dSDF/da on
    d0, -u and of dSDF/db on d0, -u (docstring of danger_field)."""
    q0 = eps + d02  # eps + |d0|^2, d0 = r_j - a
    e = q0 - d0u  # eps + d0 . d1, d1 = r_j - b
    q1 = e + (l2 - d0u)  # eps + |d1|^2
    q01 = q0 * q1
    k2 = max(l2 * q0 - d0u * d0u, _TINY)  # |d0 x u|^2 + eps l^2
    k = math.sqrt(k2)
    ratio = math.atan2(k, e) / k
    if 1e4 * k2 < e * abs(e):  # k^2 / e^2 < 1e-4, e > 0: c from its series
        x2 = k2 / (e * e)
        c = (_SERIES[0] + x2 * (_SERIES[1] + x2 * _SERIES[2])) / (e * e * e)
    else:
        c = (ratio - e / q01) / k2
    cross = 1.0 / q01 - c * e  # on d1 of dSDF/da and on d0 of dSDF/db
    return ratio, cross + c * q1, cross, cross + c * q0, c * q0


@njit(error_model="numpy")
def field_one(eps, lam1, lam2, lam3, a, b, ja, jb, qd, points, sdf, ddf, grad_sdf, ddf_dqd) -> float:
    """Danger field of one configuration into preallocated outputs; returns the sum of all outputs.

    a, b (L, 3); ja, jb (L, 3, n); qd (n,); points (m, 3); sdf, ddf (m,); grad_sdf, ddf_dqd (m, n).
    Other shapes write nothing and return NaN (``danger_field`` then names the argument).
    """
    n_links, n_joints, n_points = a.shape[0], qd.shape[0], points.shape[0]
    if (n_links == 0 or n_joints == 0 or a.shape[1] != 3 or b.shape != a.shape or points.shape[1] != 3
            or ja.shape != (n_links, 3, n_joints) or jb.shape != ja.shape or sdf.shape[0] != n_points
            or ddf.shape[0] != n_points or grad_sdf.shape != (n_points, n_joints) or ddf_dqd.shape != grad_sdf.shape):
        return np.nan
    closed = lam1 == 2.0
    zeros = np.empty(_MAX_ZEROS, dtype=np.complex128)
    n_zeros = _field_zeros(eps, lam1, lam3, closed, zeros)
    sing, taus = np.empty(2 * _MAX_ZEROS + 2, dtype=np.complex128), np.empty(2 * _MAX_ZEROS + 2, dtype=np.complex128)
    cuts = np.empty(6)
    orders, grades = np.empty(4, dtype=np.int64), np.empty(2, dtype=np.int64)
    sdf[:] = 0.0
    ddf[:] = 0.0
    grad_sdf[:] = 0.0
    ddf_dqd[:] = 0.0
    va, w, u, d0 = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    end_a, end_b = np.empty((2, 3)), np.empty((2, 3))
    for i in range(n_links):
        for x in range(3):
            va[x] = 0.0
            vb = 0.0
            for j in range(n_joints):
                va[x] += ja[i, x, j] * qd[j]
                vb += jb[i, x, j] * qd[j]
            w[x] = vb - va[x]
            u[x] = b[i, x] - a[i, x]
        l2 = max(_dot3(u, u), _TINY)
        va2, vaw, w2, uva, uw = _dot3(va, va), _dot3(va, w), _dot3(w, w), _dot3(u, va), _dot3(u, w)
        w2_safe = max(w2, _TINY)
        sv = -vaw / w2_safe  # slowest point of the link and the width of |v_s|'s kink there
        width_v = math.sqrt(max(va2 * w2 - vaw * vaw, 0.0)) / w2_safe
        still = closed and va2 == 0.0 and w2 == 0.0  # the static field in closed form is all there is
        for p in range(n_points):
            for x in range(3):
                d0[x] = points[p, x] - a[i, x]
            d02, d0u, dva, dw = _dot3(d0, d0), _dot3(d0, u), _dot3(d0, va), _dot3(d0, w)
            s0 = d0u / l2
            h2 = max(d02 - s0 * d0u, 0.0)  # squared distance from the line
            pair = (eps, lam1, lam2, lam3, closed, d02, d0u, l2, dva, dw - uva, uw, va2, vaw, w2)
            if still:
                mom = _STILL
            else:
                count = _singularities(zeros, n_zeros, s0, h2, l2, sv, width_v, sing)
                mom = _quadrature(pair, s0, h2, sv, width_v, sing, count, cuts, orders, grades, taus)
            if closed:
                sdf_p, ca0, ca1, cb0, cb1 = _static_closed_form(eps, l2, d02, d0u)
            else:
                sdf_p, ca0, ca1, cb0, cb1 = mom[7], mom[8] - mom[9], mom[9] - mom[10], mom[9], mom[10]
            sdf[p] += sdf_p
            ddf[p] += mom[0]
            # Gradients: int g(s) x(s) . ((1 - s) J_a + s J_b) ds with x = d0 - s u (f, beta) or
            # va + s w (alpha): end vectors from the moments; row 0 SDF, row 1 DDF.
            for x in range(3):
                end_a[0, x] = ca0 * d0[x] - ca1 * u[x]
                end_b[0, x] = cb0 * d0[x] - cb1 * u[x]
                end_a[1, x] = (mom[4] - mom[5]) * d0[x] - (mom[5] - mom[6]) * u[x] + (mom[1] - mom[2]) * va[x] + (mom[2] - mom[3]) * w[x]
                end_b[1, x] = mom[5] * d0[x] - mom[6] * u[x] + mom[2] * va[x] + mom[3] * w[x]
            for j in range(n_joints):
                gs = gd = 0.0
                for x in range(3):
                    gs += end_a[0, x] * ja[i, x, j] + end_b[0, x] * jb[i, x, j]
                    gd += end_a[1, x] * ja[i, x, j] + end_b[1, x] * jb[i, x, j]
                grad_sdf[p, j] += gs
                ddf_dqd[p, j] += gd
    return sdf.sum() + ddf.sum() + grad_sdf.sum() + ddf_dqd.sum()


@njit
def field_arrays(eps, lam1, lam2, lam3, a, b, ja, jb, qd, points):
    """:func:`field_one` into new arrays: (the sum of all outputs, sdf, ddf, grad_sdf, ddf_dqd);
    the arrays hold nothing where the sum is NaN (sizes the kernel refuses)."""
    m, n = points.shape[0], qd.shape[0]
    sdf, ddf, grad_sdf, ddf_dqd = np.empty(m), np.empty(m), np.empty((m, n)), np.empty((m, n))
    return field_one(eps, lam1, lam2, lam3, a, b, ja, jb, qd, points, sdf, ddf, grad_sdf, ddf_dqd), sdf, ddf, grad_sdf, ddf_dqd


@njit(error_model="numpy", parallel=True)
def field_batch(eps, lam1, lam2, lam3, a, b, ja, jb, qd, points, sdf, ddf, grad_sdf, ddf_dqd) -> float:
    """``field_one`` over a leading batch axis B, in parallel; points (B or 1, m, 3)."""
    shared = points.shape[0] == 1
    total = 0.0
    for c in prange(a.shape[0]):
        pts = points[0] if shared else points[c]
        total += field_one(eps, lam1, lam2, lam3, a[c], b[c], ja[c], jb[c], qd[c], pts, sdf[c], ddf[c], grad_sdf[c], ddf_dqd[c])
    return total
