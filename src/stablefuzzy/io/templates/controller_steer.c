/* The steer law's constants (SteerController, its law, SteerMotorInverse's nominal motor). */
typedef struct {
    sf_real lambda;           /* lambda of s_bar = edot + lambda e [1/s] */
${law_fields}    sf_real integral_gain;    /* k_i [1/s] (0: no integral action) */
    sf_real integral_bound;   /* 1 / k_i [s]: |k_i integral| <= 1 */
    sf_real control_period;   /* Ts [s] */
    sf_real eta_n_kt;         /* eta n Kt of the steer motor [N m/A] */
    sf_real resistance;       /* R [ohm] */
    sf_real kb_n;             /* Kb n [V s/rad] */
    sf_real amplifier_gain;   /* G [-] */
    sf_real command_limit;    /* [V] */
    sf_real ff_lambda_drive;  /* computed torque: lambda of the drive channel [1/s] */
    sf_real ff_coupling;      /* N^ [kg m] */
    sf_real ff_steer_inertia; /* M^_omega [kg m^2] */
    sf_real ff_cs1;           /* C^s1 [kg m^2] */
    sf_real ff_cs2;           /* C^s2 [kg m] */
    sf_real ff_friction_rolling, ff_friction_standstill; /* tau^sf rolling / at standstill [N m] */
    sf_real ff_blend_speed;   /* speed below which standstill friction blends in [m/s] */
    sf_real ff_band;          /* friction estimate's saturation width [rad/s] */
} sf_steer_params;

static const sf_steer_params sf_steer = {
${steer_params}
};

static const sf_speed_loop sf_drive = {
${drive_params}
};

void ${name}_reset(${name}_state *s)
{
    s->steer_integral = SF_C(0.0);
    s->speed_integral = SF_C(0.0);
}

int ${name}_step(${name}_state *s, const sf_real meas[${upper}_N_MEAS], const sf_real ref[${upper}_N_REF],
    sf_real volt[${upper}_N_VOLT])
{
    const sf_steer_params *P = &sf_steer;
    sf_real e, de, tau, u;
    int rc = ${upper}_OK;
    if (!sf_inputs_finite(meas, ref, volt)) return ${upper}_INPUT_NOT_FINITE;
    e = ref[1] - meas[1];  /* gamma_d - gamma [rad] */
    de = ref[3] - meas[3]; /* omega_d - omega [rad/s] */
${law_block}${feedforward_block}    /* SteerMotorInverse.voltage: i = tau/(eta n Kt), u = (R i + Kb n omega)/G, clipped */
    u = P->resistance * (tau / P->eta_n_kt) + P->kb_n * meas[3];
    volt[1] = sf_clip(u / P->amplifier_gain, -P->command_limit, P->command_limit);
    volt[0] = sf_speed_step(&sf_drive, &s->speed_integral, meas[2], ref[2]);
${integral_block}    return rc;
}
