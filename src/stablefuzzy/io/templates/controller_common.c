/* ---- controller: stablefuzzy's ${class_name}.step, operation by operation (same order of operations) --- */

/* numpy.clip: min(max(x, lo), hi) (NaN passes through). */
static sf_real sf_clip(sf_real x, sf_real lo, sf_real hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* numpy.sign of a finite value. */
static sf_real sf_sign(sf_real x)
{
    return x > SF_C(0.0) ? SF_C(1.0) : (x < SF_C(0.0) ? SF_C(-1.0) : SF_C(0.0));
}

/* 1 if every measurement and reference value is finite; else volt = NaN and 0. */
static int sf_inputs_finite(const sf_real *meas, const sf_real *ref, sf_real *volt)
{
    int k, ok = 1;
    for (k = 0; k < 4; ++k) ok = ok && isfinite(meas[k]);
    for (k = 0; k < 6; ++k) ok = ok && isfinite(ref[k]);
    if (!ok) volt[0] = volt[1] = (sf_real)NAN;
    return ok;
}

/* The drive speed loop (SpeedLoop): PI on the speed error with the cruise feed-forward scaled by v_d over its
 * reference speed, clipped; conditional integration (the integral is frozen while the output is saturated
 * and the error pushes further into it). */
typedef struct {
    sf_real feedforward;     /* cruise voltage at reference_speed [V] */
    sf_real reference_speed; /* [m/s] */
    sf_real kp;              /* [V s/m] */
    sf_real ki;              /* [V/m] */
    sf_real voltage_limit;   /* [V] */
    sf_real control_period;  /* [s] */
} sf_speed_loop;

static sf_real sf_speed_step(const sf_speed_loop *p, sf_real *integral, sf_real v, sf_real vd)
{
    sf_real err = vd - v;
    sf_real scale = p->reference_speed != SF_C(0.0) ? vd / p->reference_speed : SF_C(0.0);
    sf_real raw = p->feedforward * scale + p->kp * err + p->ki * *integral;
    int pushing = SF_FABS(raw) >= p->voltage_limit && sf_sign(err) == sf_sign(raw);
    if (!pushing) *integral = *integral + err * p->control_period;
    return sf_clip(raw, -p->voltage_limit, p->voltage_limit);
}

