# A liquid tank on trolley and bridge drives (1 m x 1 m, 0.5 m of water): the drive commands shaped.
#
# Load into both nodes:
#   smoother_node --ros-args --params-file config/sloshing_tank.yaml
#   plant_node    --ros-args --params-file config/sloshing_tank.yaml
# Every smoother parameter is listed with its meaning; see README for the table.
# One loader reads this file for the nodes and every command: an integer is fine for a float.
# Tuned at the first sloshing mode, 5.3166 rad/s (vib-smoother modes sloshing_tank); a two-piece smoother also covers modes 2 and 3.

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
    # shaped Twist axes (linear.x ... angular.z); the others pass through with limits (linear.x|linear.y|linear.z|angular.x|angular.y|angular.z)
    axes: ["linear.x", "linear.y"]
    # per-axis shaper overrides, e.g. "angular.z=zv,linear.x=three-piece"; "" for none
    axis_shapers: ""
    # frequency source: pendulum, frequency, double_pendulum, slung_load, duffing, measured (see the tuning table) (pendulum|frequency|double_pendulum|slung_load|duffing|measured)
    tuning: "frequency"
    # per-axis tuning overrides, e.g. "angular.z=frequency:2.5" (TUNING[:HZ], HZ for frequency and duffing); "" for none
    axis_tuning: ""
    # design frequency when tuning is frequency or duffing [Hz] [0.01, 100.0]
    frequency_hz: 0.84617
    # cable length used until a cable_length measurement arrives (and the hook cable of a double pendulum) [m] [0.05, 500.0]
    cable_length_m: 5.0
    # hook-to-payload rigging length of a double pendulum [m] [0.05, 100.0]
    second_length_m: 1.0
    # payload/hook mass (double_pendulum) or load/vehicle mass (slung_load) [-] [0.0, 100.0]
    mass_ratio: 1.0
    # cubic stiffness ratio eps of the Duffing mode [1/unit^2] [-10.0, 10.0]
    duffing_epsilon: 0.0
    # expected vibration amplitude of the Duffing mode [unit] [0.0, 100.0]
    duffing_amplitude: 0.0
    # added to every hook-cable length (the hook and its rigging below the measured cable) [m] [0.0, 50.0]
    rigging_offset_m: 0.0
    # smallest plausible cable length; lower readings refused [m] [0.05, 500.0]
    min_length_m: 0.5
    # largest plausible cable length; higher readings refused [m] [0.05, 500.0]
    max_length_m: 60.0
    # fastest believable length change; faster jumps are slewed at this rate [m/s] [0.001, 100.0]
    max_length_rate_mps: 2.0
    # age after which a length stream counts as stale and the length-tuned axes fall back to a two-piece smoother at max_length_m (0: never) [s] [0.0, 3600.0]
    length_timeout_s: 0.0
    # per-axis speed limit, Twist order [m/s, rad/s] [0.0, 100.0]
    max_velocity: [0.5, 0.5, 0.0, 0.0, 0.0, 0.0]
    # per-axis acceleration limit, Twist order; a stop from max_velocity takes at most 60 s [m/s^2, rad/s^2] [1e-06, 1000.0]
    max_acceleration: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
    # per-axis deadband on the operator command, Twist order [m/s, rad/s] [0.0, 10.0]
    deadband: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    # no command for this long: shaped stop to zero [s] [0.01, 60.0]
    command_timeout_s: 0.5
    # the drive's own command watchdog: with no command for this long it stops on its own (plant_node: its command_timeout_s); a longer gap between ticks (a stall) restarts the output from zero, a shorter one is caught up, as the drive still holds the last command; at least two tick periods [s] [0.01, 60.0]
    drive_timeout_s: 1.0
    # shaping, or bypass (limits only) (shaping|bypass)
    mode: "shaping"
    # give every shaped axis the longest kernel, so diagonal moves stay on their line
    synchronize_axes: true
    # time constant of a velocity loop the command drives (a vehicle, a slow drive): the kernel gets a lead 1 + lead_time_s s so that loop follows the shaped command; smoothers of two or more pieces only; 0 for none [s] [0.0, 10.0]
    lead_time_s: 0.0
    # Twist axis that commands the hoist, up positive (the cable shortens), passed through; with it, pendulum-tuned axes place their kernels along the cable's course the hoist command predicts, while a measured cable length is live (docs/theory.md 4.6); "" for none; fixed at configure, where the look-ahead's compiled code loads (that load would hold a tick for up to a second) (""|linear.x|linear.y|linear.z|angular.x|angular.y|angular.z) (read-only)
    hoist_axis: ""
    # correct the travel that live retunes would add or lose, so each axis stops where its limited command integrates to
    conserve_distance: true
    # per-axis travel limits with position feedback, e.g. "linear.x=0.0:25.0" [m or rad]; "" for none
    soft_limits: ""
    # stop this far inside a soft limit [m or rad] [0.0, 100.0]
    soft_limit_margin: 0.05
    # a move_to is corrected in closed loop until the position error is below this [m or rad] [1e-05, 1.0]
    move_tolerance: 0.005
    # TwistStamped in and out instead of Twist (read-only)
    use_stamped: false
    # hardware_id of the diagnostic statuses (the crane or drive this node serves) (read-only)
    hardware_id: "vib_smoother"
    # configure and activate at start-up, without a lifecycle manager (read-only)
    autostart: true
    # position feedback: AXIS=JOINT of the position JointState, e.g. "linear.x=trolley,angular.z=slew"; "" for none (read-only)
    position_joints: ""
    # joint of the swing JointState that tuning measured tracks (read-only)
    swing_joint: "swing_x"
    # parameters that refuse changes at run time, e.g. ["max_velocity", "max_acceleration", "mode", "shaper"] (a site lock); shaper also locks axis_shapers, tuning axis_tuning, and mode axes (read-only)
    locked_parameters: []

plant:
  ros__parameters:
    # the plant to simulate (bridge_crane|double_pendulum|distributed_payload|tower_crane|dual_crane|quadrotor_slung_load|helicopter_slung_load|quadrotor_slung_container|flexible_link|sloshing_tank|pendulum_sloshing|link_sloshing) (read-only)
    model: "sloshing_tank"
    # simulation step and publish rate [Hz] [1.0, 2000.0] (read-only)
    rate_hz: 100.0
    # publish /clock with the simulated time (read-only)
    publish_clock: false
    # TwistStamped commands instead of Twist (read-only)
    use_stamped: false
    # no command for this long: the drives are commanded to stop (their own deceleration applies) [s] [0.01, 60.0] (read-only)
    command_timeout_s: 1.0
    # configure and activate at start-up, without a lifecycle manager (read-only)
    autostart: true
    # integrate the real time elapsed between ticks (a late tick integrates longer), so the simulation keeps wall time under load (read-only)
    real_time: true
    # with use_stamped and real_time: each command acts at its header stamp plus this delay, on arrival if it comes later, and never more than twice this after arrival (choose it above the sender's period; a drive with a setpoint buffer: the scheduling jitter of the sender and the middleware no longer reaches the physics); 0: on arrival [s] [0.0, 1.0] (read-only)
    playout_delay_s: 0.0
    # rectangular, or cylindrical (tank_length_m is then the diameter) (rectangular|cylindrical)
    tank_shape: "rectangular"
    # tank extent along linear.x (diameter if cylindrical) [m] [0.01, 100.0]
    tank_length_m: 1.0
    # still liquid depth [m] [0.001, 100.0]
    liquid_depth_m: 0.5
    # liquid mass [kg] [0.001, 10000000.0]
    liquid_mass_kg: 500.0
    # damping ratio of every sloshing mode [-] [0.0, 0.5]
    slosh_damping_ratio: 0.005
    # velocity-loop time constant of the drives [s] [0.0001, 10.0]
    drive_time_constant_s: 0.05
    # acceleration limit of the drives [m/s^2 or rad/s^2] [0.001, 1000.0]
    drive_max_acceleration: 5.0
    # tank extent along linear.y, rectangular 3-D [m] [0.01, 100.0]
    tank_width_m: 1.0
    # sloshing modes kept per direction [1, 5]
    slosh_modes: 3
    # linear, or duffing: the amplitude-dependent first mode (rectangular tanks) (linear|duffing)
    slosh_model: "linear"
    # motion along x only (linear.y ignored)
    planar: true
