# Bridge crane with hook and payload on rigging: both modes shaped.
#
# Load into both nodes:
#   smoother_node --ros-args --params-file config/double_pendulum_crane.yaml
#   plant_node    --ros-args --params-file config/double_pendulum_crane.yaml
# Every smoother parameter is listed with its meaning; see README for the table.
# Numbers are floats (5.0, not 5): ROS parameters are typed.

smoother:
  ros__parameters:
    # shaper or smoother for the shaped axes (none|zv|zvd|mzv|ei|mei|two-hump-ei|three-hump-ei|one-piece|two-piece|three-piece|four-piece)
    shaper: "two-piece"
    # design damping ratio of the swing mode [-] [0.0, 0.95]
    damping_ratio: 0.0
    # tolerable residual vibration for EI-type and three-piece [-] [0.001, 0.5]
    vtol: 0.05
    # order of the two-piece family: 1 two-piece, 2 s2D, 3 s3D [-] [1, 8]
    derivatives: 1
    # output (tick) rate of cmd_vel_smoothed [Hz] [1.0, 1000.0] (read-only)
    rate_hz: 100.0
    # shaped Twist axes (linear.x ... angular.z); the others pass through with limits
    axes: ["linear.x", "linear.y"]
    # per-axis shaper overrides, e.g. "angular.z=zv,linear.x=three-piece"; "" for none
    axis_shapers: ""
    # frequency source: pendulum (sqrt(g/L)), frequency, double_pendulum (both modes), slung_load, duffing (pendulum|frequency|double_pendulum|slung_load|duffing)
    tuning: "double_pendulum"
    # per-axis tuning overrides, e.g. "angular.z=frequency:2.5" (TUNING[:HZ], HZ for frequency and duffing); "" for none
    axis_tuning: ""
    # design frequency when tuning is frequency or duffing [Hz] [0.01, 100.0]
    frequency_hz: 0.5
    # cable length used until a cable_length measurement arrives (and the hook cable of a double pendulum) [m] [0.05, 500.0]
    cable_length_m: 5.0
    # hook-to-payload rigging length of a double pendulum [m] [0.05, 100.0]
    second_length_m: 1.5
    # payload/hook mass (double_pendulum) or load/vehicle mass (slung_load) [-] [0.0, 100.0]
    mass_ratio: 5.0
    # cubic stiffness ratio eps of the Duffing mode [1/unit^2] [-10.0, 10.0]
    duffing_epsilon: 0.0
    # expected vibration amplitude of the Duffing mode [unit] [0.0, 100.0]
    duffing_amplitude: 0.0
    # added to every hook-cable length (the hook and its rigging below the measured cable) [m] [0.0, 50.0]
    rigging_offset_m: 0.0
    # smallest plausible cable length; lower readings refused [m] [0.05, 500.0]
    min_length_m: 1.0
    # largest plausible cable length; higher readings refused [m] [0.05, 500.0]
    max_length_m: 30.0
    # fastest believable length change; faster jumps are slewed at this rate [m/s] [0.001, 100.0]
    max_length_rate_mps: 2.0
    # age after which a length stream counts as stale and the length-tuned axes fall back to a two-piece smoother at max_length_m (0: never) [s] [0.0, 3600.0]
    length_timeout_s: 2.0
    # per-axis speed limit, Twist order [m/s, rad/s] [0.0, 100.0]
    max_velocity: [1.0, 0.8, 0.3, 0.0, 0.0, 0.0]
    # per-axis acceleration limit, Twist order [m/s^2, rad/s^2] [1e-06, 1000.0]
    max_acceleration: [0.5, 0.4, 0.3, 0.1, 0.1, 0.1]
    # per-axis deadband on the operator command, Twist order [m/s, rad/s] [0.0, 10.0]
    deadband: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    # no command for this long: shaped stop to zero [s] [0.01, 60.0]
    command_timeout_s: 0.5
    # shaping, or bypass (limits only) (shaping|bypass)
    mode: "shaping"
    # give every shaped axis the longest kernel, so diagonal moves stay on their line
    synchronize_axes: true
    # TwistStamped in and out instead of Twist (read-only)
    use_stamped: false

plant:
  ros__parameters:
    model: "double_pendulum"
    rate_hz: 100.0
    publish_clock: false
    use_stamped: false
    command_timeout_s: 1.0
    cable_length_m: 5.0
    hook_mass_kg: 100.0
    payload_mass_kg: 500.0
    damping_per_s: 0.0
    wind_force_x_n: 0.0
    wind_force_y_n: 0.0
    gust_force_n: 0.0
    gust_period_s: 7.0
    min_cable_m: 0.5
    planar: false
    rigging_length_m: 1.5
    drive_time_constant_s: 0.05
    drive_max_acceleration: 5.0
