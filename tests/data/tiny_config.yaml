# silo-jamming configuration. Units are cgs throughout (cm, g, s).
# The values below are those of the paper (G. Pérez, "Statistics of Jamming in the
# discharge of a 2-D Silo"); `presets` overrides some of them, and `preset` picks
# which preset the sweep runs.  `snakemake --cores 2 --config preset=paper` runs
# the paper's parameters.  Every key is checked against schemas/config.schema.yaml.

preset: tiny             # the tests' preset

disks:
  n: 2000                # number of disks N
  d_ave: 0.5             # mean diameter d_ave [cm]
  delta_d: 0.05          # maximum deviation Δd [cm]: d_i = d_ave + x Δd, x uniform in [-1, 1]
  density: 0.8           # area density σ [g/cm^2]; mass m_i = σ π d_i^2 / 4
  size_classes: 8        # atom types the diameters are binned into, so that each pair gets the
                         # damping that gives exactly ε for its mean effective mass

contact:
  kn: 4.0e+6             # normal stiffness κ [dyn/cm = g/s^2]
  kt_over_kn: 0.333333   # tangential stiffness k_t/κ; 1/3 gives equal normal and tangential
                         # contact frequencies for uniform disks (I = m r^2/2)
  gammat_over_gamman: 0.5 # tangential / normal viscous damping rate (applied while sticking)
  friction: 0.5          # Coulomb friction coefficient μ (static = dynamic)
  restitution: 0.9       # normal restitution coefficient ε (disk-disk and disk-wall)

silo:
  width: 15.0            # bottom size D [cm]
  gravity: 981.0         # g [cm/s^2]

time:
  dt_over_tcoll: 0.01    # time step as a fraction of t_coll = π sqrt(m_ave/κ)
  neighbor_skin: 0.2     # LIGGGHTS neighbour-list skin, in d_ave (costs time both ways; see the benchmark)

protocol:
  jam_c: 8.0             # jam when v_max < v_0/c and no exit for c t_0 (t_0 = sqrt(d_ave/g), v_0 = g t_0)
  tap_amplitude: 0.6     # tap: silo displaced by A sin(2πνt) for half a period; A [cm]
  tap_frequency: 8.0     # ν [Hz]
  reinject_below: 1.3    # a disk is re-injected once its centre is this many d_ave below the bottom
  reinject_above: 5.5    # ... at this many d_ave above the surface of the packing
  relax_speed: 0.05      # the initial relaxation ends when v_max < relax_speed v_0
  initial_speed: 0.5     # r.m.s. of each velocity component on the initial grid, in v_0
  check_every: 0.1       # jam / re-injection checks every check_every t_0 of simulated time
  max_relax_time: 20.0   # [s] simulated; a packing that does not relax by then is an error
  max_time: 20000.0      # [s] simulated time limit of one run: reaching it is an error (never jams again?)
  max_overlap: 0.1       # a jammed configuration with an overlap above this many d_ave is an error
  max_speed: 50.0        # a disk faster than this many v_0 means the integration blew up: an error
  max_null_taps: 200     # more consecutive null avalanches than this: the silo never unjams, an error

sweep:
  R: [3.4, 3.5, 3.6, 3.7, 3.8, 3.9, 4.0, 4.1, 4.2, 4.3, 4.4, 4.5]  # hole size d_h / d_ave
  seeds: [1, 2, 3, 4]    # one run (initial packing and velocities) per seed and R
  avalanches: 250        # avalanches collected by each run (after the first discharge)
  segment_avalanches: 50

output:
  jam_dump_every: 1      # dump every k-th jammed configuration (positions, radii, velocities)

analysis:
  histogram_bin: 4       # bin width of n(s) [disks]
  figure_R: 3.6          # R of the histogram and cumulative figures (nearest swept R is used)

presets:
  tiny:                  # a silo of 150 disks, 8 d_ave wide: seconds per run, for tests
    disks:
      n: 150
    silo:
      width: 4.0
    contact:
      kn: 4.0e+5
    time:
      dt_over_tcoll: 0.02
    protocol:
      max_time: 30.0
    sweep:
      R: [2.6, 2.8, 3.0]
      seeds: [1]
      avalanches: 4
      segment_avalanches: 2
    analysis:
      figure_R: 2.8
      bootstrap: 10
      lr_sims: 5
