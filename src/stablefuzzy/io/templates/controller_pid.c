/* The PID's constants (SteerPID). */
typedef struct {
    sf_real kp;             /* [V/rad] */
    sf_real ki;             /* [V/(rad s)] */
    sf_real kd;             /* [V s/rad] */
    sf_real filter_gain;    /* Ts / (T_f + Ts) of the rate filter [-] */
    sf_real ki_tt;          /* k_i T_t of the back-calculation [V/rad] */
    sf_real control_period; /* Ts [s] */
    sf_real voltage_limit;  /* [V] */
} sf_pid_params;

static const sf_pid_params sf_pid = {
${pid_params}
};

static const sf_speed_loop sf_drive = {
${drive_params}
};

void ${name}_reset(${name}_state *s)
{
    s->integral = SF_C(0.0);
    s->rate = SF_C(0.0);
    s->speed_integral = SF_C(0.0);
}

int ${name}_step(${name}_state *s, const sf_real meas[${upper}_N_MEAS], const sf_real ref[${upper}_N_REF],
    sf_real volt[${upper}_N_VOLT])
{
    const sf_pid_params *P = &sf_pid;
    sf_real e, rate, raw, u;
    if (!sf_inputs_finite(meas, ref, volt)) return ${upper}_INPUT_NOT_FINITE;
    e = ref[1] - meas[1];                                  /* gamma_d - gamma [rad] */
    rate = s->rate + P->filter_gain * (meas[3] - s->rate); /* filtered steer rate [rad/s] */
    raw = P->kp * e + P->ki * s->integral + P->kd * (ref[3] - rate);
    u = sf_clip(raw, -P->voltage_limit, P->voltage_limit);
    volt[1] = u;
    volt[0] = sf_speed_step(&sf_drive, &s->speed_integral, meas[2], ref[2]);
${integral_block}    s->rate = rate;
    return ${upper}_OK;
}
