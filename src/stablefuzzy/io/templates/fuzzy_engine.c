/* ---- fuzzy engine: the algorithm of stablefuzzy.fuzzy (exact piecewise-linear centroid) --------------- *
 * Singleton fuzzification of inputs clipped to their ranges; memberships with MATLAB's conventions (as
 * stablefuzzy.fuzzy.membership); AND min|prod, OR max|probor, NOT 1 - mu, rule weights; Mamdani: implied
 * trapezoids (min: clipped, prod: scaled), aggregation max (upper envelope with pairwise crossings) | sum |
 * probor (Gauss-Legendre, exact for the polynomial), closed-form centroid; Sugeno: weighted average / sum.
 * No dynamic allocation, no mutable global state: scratch lives on the stack, sized by the SF_MAX_* macros. */

enum { SF_TRAP = 0, SF_GAUSS, SF_GAUSS2, SF_GBELL, SF_SIG, SF_DSIG, SF_PSIG, SF_SMF, SF_ZMF, SF_PIMF };
enum { SF_AGG_MAX = 0, SF_AGG_SUM = 1, SF_AGG_PROBOR = 2, SF_AGG_SUM_PER_RULE = 3 };
enum { SF_OK = 0, SF_NO_RULE_FIRED = 1, SF_INPUT_NOT_FINITE = 2 };

/* A fuzzy system as constant tables (every array static const; see the generator, stablefuzzy.io._c_fuzzy). */
typedef struct {
    int n_in, n_out, n_rules;
    const int *in_first;           /* n_in + 1: terms of input i are in_first[i] .. in_first[i + 1] - 1 */
    const unsigned char *in_kind;  /* membership family of every input term (SF_TRAP ...) */
    const sf_real (*in_par)[4];    /* its parameters (trimf a b c -> trapezoid a b b c) */
    const sf_real (*in_rng)[2];    /* input ranges: inputs are clipped to them */
    const int *ant;                /* n_rules x n_in: term index within the input, -1 = don't care */
    const unsigned char *neg;      /* n_rules x n_in: 1 = NOT */
    const unsigned char *is_or;    /* n_rules: 1 = OR connective */
    const sf_real *wt;             /* n_rules: rule weights */
    const int *con;                /* n_rules x n_out: term index within the output, -1 = none */
    const int *out_first;          /* n_out + 1 */
    const sf_real *out_par;        /* Mamdani: 4 per term (trapezoid); Sugeno: n_in + 1 per term (p, r) */
    const sf_real (*out_rng)[2];
    int sugeno, wtsum, and_prod, or_probor, imp_prod, agg;
    int no_fire_raise;             /* 1: NaN and SF_NO_RULE_FIRED; 0: no_fire_value */
    const sf_real *no_fire_value;  /* n_out */
    const sf_real *gl_x, *gl_w;    /* Gauss-Legendre on [0, 1]: row k - 1 holds the k-node rule */
    int n_gl;                      /* rows (and columns) of the table */
    int n_grid;                    /* > 0: the rules form a complete AND grid (no OR, NOT, don't care) */
    const int *grid;               /* n_grid: rule of each combination of input terms (row-major), -1 = none */
    const int *strides;            /* n_in: row-major strides of the grid */
} sf_fis;

static sf_real sf_trap(sf_real x, const sf_real *p)
{
    if (x < p[0] || x > p[3]) return SF_C(0.0);
    if (x < p[1]) return (x - p[0]) / (p[1] - p[0]);
    if (x <= p[2]) return SF_C(1.0);
    return (p[3] - x) / (p[3] - p[2]);
}

static sf_real sf_gauss(sf_real x, sf_real s, sf_real c)
{
    sf_real d = x - c;
    return SF_EXP(-(d * d) / (SF_C(2.0) * s * s));
}

static sf_real sf_sigmoid(sf_real a, sf_real c, sf_real x)
{
    return SF_C(0.5) * (SF_C(1.0) + SF_TANH(SF_C(0.5) * a * (x - c)));
}

static sf_real sf_smf(sf_real a, sf_real b, sf_real x)
{
    sf_real mid = SF_C(0.5) * (a + b), t;
    if (a >= b) return x >= mid ? SF_C(1.0) : SF_C(0.0);
    if (x <= a) return SF_C(0.0);
    if (x <= mid) {
        t = (x - a) / (b - a);
        return SF_C(2.0) * (t * t);
    }
    if (x < b) {
        t = (x - b) / (b - a);
        return SF_C(1.0) - SF_C(2.0) * (t * t);
    }
    return SF_C(1.0);
}

/* Membership degree of one term, exactly as stablefuzzy.fuzzy.membership defines it. */
static sf_real sf_membership(int kind, const sf_real *p, sf_real x)
{
    sf_real l, r;
    switch (kind) {
    case SF_TRAP: return sf_trap(x, p);
    case SF_GAUSS: return sf_gauss(x, p[0], p[1]);
    case SF_GAUSS2:
        l = x <= p[1] ? sf_gauss(x, p[0], p[1]) : SF_C(1.0);
        r = x >= p[3] ? sf_gauss(x, p[2], p[3]) : SF_C(1.0);
        return l * r;
    case SF_GBELL: return SF_C(1.0) / (SF_C(1.0) + SF_POW(SF_FABS((x - p[2]) / p[0]), SF_C(2.0) * p[1]));
    case SF_SIG: return sf_sigmoid(p[0], p[1], x);
    case SF_DSIG: return SF_FABS(sf_sigmoid(p[0], p[1], x) - sf_sigmoid(p[2], p[3], x));
    case SF_PSIG: return sf_sigmoid(p[0], p[1], x) * sf_sigmoid(p[2], p[3], x);
    case SF_SMF: return sf_smf(p[0], p[1], x);
    case SF_ZMF: return sf_smf(-p[1], -p[0], -x);
    default: return sf_smf(p[0], p[1], x) * sf_smf(-p[3], -p[2], -x); /* SF_PIMF */
    }
}

/* Firing strength of rule r (without its weight) from the degrees mu of every input term. */
static sf_real sf_firing(const sf_fis *f, int r, const sf_real *mu)
{
    const int *ant = f->ant + r * f->n_in;
    const unsigned char *neg = f->neg + r * f->n_in;
    sf_real acc, v;
    int i;
    if (f->is_or[r]) {
        acc = SF_C(0.0);
        for (i = 0; i < f->n_in; ++i) {
            if (ant[i] < 0) continue;
            v = mu[f->in_first[i] + ant[i]];
            if (neg[i]) v = SF_C(1.0) - v;
            if (f->or_probor) acc = acc + v - acc * v;
            else if (v > acc) acc = v;
        }
        return acc;
    }
    acc = SF_C(1.0);
    for (i = 0; i < f->n_in; ++i) {
        if (ant[i] < 0) continue;
        v = mu[f->in_first[i] + ant[i]];
        if (neg[i]) v = SF_C(1.0) - v;
        if (f->and_prod) acc *= v;
        else if (v < acc) acc = v;
        if (acc == SF_C(0.0)) break; /* stays 0: the rule does not fire */
    }
    return acc;
}

/* Firing strengths of a complete AND grid of rules: only the combinations of non-zero terms are visited (with
 * strong triangular partitions at most 2 terms per input are non-zero); every other rule has strength 0. */
static void sf_grid_firing(const sf_fis *f, const sf_real *mu, sf_real *w)
{
    int act[SF_MAX_IN][SF_MAX_IN_TERMS], nact[SF_MAX_IN], i, t, r, k, combo, rem, idx, total = 1;
    sf_real acc, v;
    for (r = 0; r < f->n_rules; ++r) w[r] = SF_C(0.0);
    for (i = 0; i < f->n_in; ++i) {
        nact[i] = 0;
        for (t = f->in_first[i]; t < f->in_first[i + 1]; ++t)
            if (mu[t] > SF_C(0.0)) act[i][nact[i]++] = t - f->in_first[i];
        total *= nact[i];
    }
    for (combo = 0; combo < total; ++combo) { /* mixed-radix counter over the active terms */
        rem = combo;
        idx = 0;
        acc = SF_C(1.0);
        for (i = f->n_in - 1; i >= 0; --i) {
            k = act[i][rem % nact[i]];
            rem /= nact[i];
            idx += k * f->strides[i];
            v = mu[f->in_first[i] + k];
            if (f->and_prod) acc *= v;
            else if (v < acc) acc = v;
        }
        r = f->grid[idx];
        if (r >= 0) w[r] = acc * f->wt[r];
    }
}

/* Integral and first moment over [xl, xr] = [x0, x1] n [lo, hi] of the line through (x0, y0), (x1, y1). */
static void sf_segment(sf_real x0, sf_real y0, sf_real x1, sf_real y1, sf_real lo, sf_real hi,
                       sf_real *area, sf_real *moment)
{
    sf_real xl, xr, s, yl, yr, w;
    if (x1 <= x0) return;
    xl = x0 > lo ? x0 : lo;
    xr = x1 < hi ? x1 : hi;
    if (xr <= xl) return;
    s = (y1 - y0) / (x1 - x0);
    yl = y0 + s * (xl - x0);
    yr = y0 + s * (xr - x0);
    w = xr - xl;
    *area += SF_C(0.5) * w * (yl + yr);
    *moment += w / SF_C(6.0) * (xl * (SF_C(2.0) * yl + yr) + xr * (yl + SF_C(2.0) * yr));
}

/* Values at xa, xb of the implied trapezoid t (height h) on a breakpoint interval (one linear piece). */
static void sf_set_value(sf_real xa, sf_real xb, const sf_real *t, sf_real h, sf_real *fa, sf_real *fb)
{
    sf_real xm = SF_C(0.5) * (xa + xb);
    if (xm < t[1]) {
        *fa = h * (xa - t[0]) / (t[1] - t[0]);
        *fb = h * (xb - t[0]) / (t[1] - t[0]);
    } else if (xm <= t[2]) {
        *fa = h;
        *fb = h;
    } else {
        *fa = h * (t[3] - xa) / (t[3] - t[2]);
        *fb = h * (t[3] - xb) / (t[3] - t[2]);
    }
}

/* Sorts v[from .. n-1] ascending (insertion sort: the input is nearly sorted). */
static void sf_sort(sf_real *v, int from, int n)
{
    int i, j;
    sf_real x;
    for (i = from + 1; i < n; ++i) {
        x = v[i];
        for (j = i - 1; j >= from && v[j] > x; --j) v[j + 1] = v[j];
        v[j + 1] = x;
    }
}

/* Area and moment of the upper envelope of the lines (fa[k] -> fb[k]) on [xa, xb]: linear between crossings. */
static void sf_envelope(sf_real xa, sf_real xb, const sf_real *fa, const sf_real *fb, int active,
                        sf_real *area, sf_real *moment)
{
    sf_real ts[SF_MAX_SETS * (SF_MAX_SETS - 1) / 2 + 2];
    sf_real w = xb - xa, x0 = xa, y0, x1, y1, v1, da, db, ww;
    int nt = 0, k, j, q;
    ts[nt++] = SF_C(0.0);
    for (k = 0; k < active; ++k)
        for (j = k + 1; j < active; ++j) {
            da = fa[k] - fa[j];
            db = fb[k] - fb[j];
            if (da * db < SF_C(0.0)) ts[nt++] = da / (da - db);
        }
    ts[nt++] = SF_C(1.0);
    sf_sort(ts, 1, nt - 1);
    y0 = fa[0];
    for (k = 1; k < active; ++k)
        if (fa[k] > y0) y0 = fa[k];
    for (q = 1; q < nt; ++q) {
        y1 = SF_C(0.0);
        for (k = 0; k < active; ++k) {
            v1 = fa[k] + (fb[k] - fa[k]) * ts[q];
            if (v1 > y1) y1 = v1;
        }
        x1 = q == nt - 1 ? xb : xa + w * ts[q];
        ww = x1 - x0;
        *area += SF_C(0.5) * ww * (y0 + y1);
        *moment += ww / SF_C(6.0) * (x0 * (SF_C(2.0) * y0 + y1) + x1 * (y0 + SF_C(2.0) * y1));
        x0 = x1;
        y0 = y1;
    }
}

/* Area and moment of 1 - prod(1 - f_k) on [xa, xb]: Gauss-Legendre with ceil((active + 2) / 2) nodes. */
static void sf_probor(const sf_fis *f, sf_real xa, sf_real xb, const sf_real *fa, const sf_real *fb, int active,
                      sf_real *area, sf_real *moment)
{
    sf_real w = xb - xa, t, prod, y, x, g;
    int n = (active + 3) / 2, q, k;
    if (n > f->n_gl) n = f->n_gl;
    for (q = 0; q < n; ++q) {
        t = f->gl_x[(n - 1) * f->n_gl + q];
        g = f->gl_w[(n - 1) * f->n_gl + q];
        prod = SF_C(1.0);
        for (k = 0; k < active; ++k) prod *= SF_C(1.0) - (fa[k] + (fb[k] - fa[k]) * t);
        y = SF_C(1.0) - prod;
        x = xa + w * t;
        *area += w * g * y;
        *moment += w * g * x * y;
    }
}

/* Area and moment over [lo, hi] of the aggregate of m implied sets (term p[terms[k]], level h[k]). */
static void sf_integrate(const sf_fis *f, const int *terms, const sf_real *h, int m, const sf_real *p,
                         sf_real lo, sf_real hi, int agg, sf_real *area, sf_real *moment)
{
    sf_real tx[SF_MAX_SETS][4], bp[2 + 4 * SF_MAX_SETS], fa[SF_MAX_SETS], fb[SF_MAX_SETS], v, xa, xb, w;
    int k, j, nb = 0, i, active;
    for (k = 0; k < m; ++k) {
        const sf_real *q = p + 4 * terms[k];
        tx[k][0] = q[0];
        tx[k][3] = q[3];
        if (f->imp_prod || h[k] >= SF_C(1.0)) {
            tx[k][1] = q[1];
            tx[k][2] = q[2];
        } else {
            tx[k][1] = q[0] + h[k] * (q[1] - q[0]);
            tx[k][2] = q[3] - h[k] * (q[3] - q[2]);
        }
    }
    *area = SF_C(0.0);
    *moment = SF_C(0.0);
    if (agg == SF_AGG_SUM || agg == SF_AGG_SUM_PER_RULE || m == 1) {
        for (k = 0; k < m; ++k) { /* linear in the sets: the three edges of every trapezoid */
            sf_segment(tx[k][0], SF_C(0.0), tx[k][1], h[k], lo, hi, area, moment);
            sf_segment(tx[k][1], h[k], tx[k][2], h[k], lo, hi, area, moment);
            sf_segment(tx[k][2], h[k], tx[k][3], SF_C(0.0), lo, hi, area, moment);
        }
        return;
    }
    bp[nb++] = lo; /* breakpoints: the range ends and every vertex inside */
    for (k = 0; k < m; ++k)
        for (j = 0; j < 4; ++j) {
            v = tx[k][j];
            if (lo < v && v < hi && (j == 0 || v > tx[k][j - 1])) bp[nb++] = v;
        }
    bp[nb++] = hi;
    sf_sort(bp, 0, nb);
    for (i = 0; i < nb - 1; ++i) {
        xa = bp[i];
        xb = bp[i + 1];
        if (xb <= xa) continue;
        active = 0;
        for (k = 0; k < m; ++k) {
            if (xb <= tx[k][0] || xa >= tx[k][3]) continue;
            sf_set_value(xa, xb, tx[k], h[k], &fa[active], &fb[active]);
            ++active;
        }
        if (active == 0) continue;
        w = xb - xa;
        if (active == 1) {
            *area += SF_C(0.5) * w * (fa[0] + fb[0]);
            *moment += w / SF_C(6.0) * (xa * (SF_C(2.0) * fa[0] + fb[0]) + xb * (fa[0] + SF_C(2.0) * fb[0]));
        } else if (agg == SF_AGG_MAX) {
            sf_envelope(xa, xb, fa, fb, active, area, moment);
        } else {
            sf_probor(f, xa, xb, fa, fb, active, area, moment);
        }
    }
}

/* Mamdani outputs from the weighted firing strengths w (NaN where nothing fired). */
static void sf_mamdani(const sf_fis *f, const sf_real *w, sf_real *out)
{
    int terms[SF_MAX_SETS], o, r, k, n, t, merge = f->agg;
    sf_real level[SF_MAX_SETS], area, moment;
    if (f->agg == SF_AGG_SUM && !f->imp_prod) merge = SF_AGG_SUM_PER_RULE; /* only prod sums per term */
    for (o = 0; o < f->n_out; ++o) {
        n = 0;
        for (r = 0; r < f->n_rules; ++r) {
            t = f->con[r * f->n_out + o];
            if (!(w[r] > SF_C(0.0)) || t < 0) continue;
            k = n;
            if (merge == SF_AGG_MAX || merge == SF_AGG_SUM) /* the same term's sets merge */
                for (k = 0; k < n; ++k)
                    if (terms[k] == t) break;
            if (k == n) {
                terms[n] = t;
                level[n++] = w[r];
            } else if (merge == SF_AGG_SUM) {
                level[k] += w[r];
            } else if (w[r] > level[k]) {
                level[k] = w[r];
            }
        }
        if (n == 0) {
            out[o] = (sf_real)NAN;
            continue;
        }
        sf_integrate(f, terms, level, n, f->out_par + 4 * f->out_first[o], f->out_rng[o][0], f->out_rng[o][1],
                     f->agg, &area, &moment);
        out[o] = area > SF_C(0.0) ? moment / area : (sf_real)NAN;
    }
}

/* Sugeno outputs: sum w z / sum w (wtaver) or sum w z (wtsum); NaN where the total firing is 0. */
static void sf_sugeno(const sf_fis *f, const sf_real *x, const sf_real *w, sf_real *out)
{
    int o, r, t, i;
    sf_real num, den, z;
    const sf_real *p;
    for (o = 0; o < f->n_out; ++o) {
        num = SF_C(0.0);
        den = SF_C(0.0);
        for (r = 0; r < f->n_rules; ++r) {
            t = f->con[r * f->n_out + o];
            if (t < 0) continue;
            p = f->out_par + (f->n_in + 1) * (f->out_first[o] + t);
            z = SF_C(0.0);
            for (i = 0; i < f->n_in; ++i) z += p[i] * x[i];
            z += p[f->n_in];
            num += w[r] * z;
            den += w[r];
        }
        out[o] = den > SF_C(0.0) ? (f->wtsum ? num : num / den) : (sf_real)NAN;
    }
}

/* Outputs of system f at inputs in: SF_OK, SF_NO_RULE_FIRED (policy "raise": NaN outputs) or
 * SF_INPUT_NOT_FINITE (every output NaN). */
static int sf_eval(const sf_fis *f, const sf_real *in, sf_real *out)
{
    sf_real x[SF_MAX_IN], mu[SF_MAX_IN_TERMS], w[SF_MAX_RULES], v;
    int i, t, r, o, status = SF_OK;
    for (i = 0; i < f->n_in; ++i) {
        v = in[i];
        if (!isfinite(v)) {
            for (o = 0; o < f->n_out; ++o) out[o] = (sf_real)NAN;
            return SF_INPUT_NOT_FINITE;
        }
        if (v < f->in_rng[i][0]) v = f->in_rng[i][0];
        else if (v > f->in_rng[i][1]) v = f->in_rng[i][1];
        x[i] = v;
        for (t = f->in_first[i]; t < f->in_first[i + 1]; ++t) mu[t] = sf_membership(f->in_kind[t], f->in_par[t], v);
    }
    if (f->n_grid > 0) sf_grid_firing(f, mu, w);
    else
        for (r = 0; r < f->n_rules; ++r) w[r] = sf_firing(f, r, mu) * f->wt[r];
    if (f->sugeno) sf_sugeno(f, x, w, out);
    else sf_mamdani(f, w, out);
    for (o = 0; o < f->n_out; ++o) {
        if (!isnan(out[o])) continue;
        if (f->no_fire_raise) status = SF_NO_RULE_FIRED;
        else out[o] = f->no_fire_value[o];
    }
    return status;
}
