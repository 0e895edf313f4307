# silo-jamming configuration. Units are cgs throughout (cm, g, s).
# The values below are those of the paper (G. Pérez, "Statistics of Jamming in the
# discharge of a 2-D Silo"); `presets` overrides some of them, and `preset` picks
# which preset the sweep runs.  `snakemake --cores 2 --config preset=paper` runs
# the paper's parameters.  Every key is checked against schemas/config.schema.yaml.

preset: quick            # name of an entry of `presets` (paper | quick | ...)
engine: liggghts         # the DEM program: liggghts (LIGGGHTS 3.8) or lammps (LAMMPS' lmp, GRANULAR package)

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
  wall_friction: null    # disk-wall Coulomb friction; null: the disks' μ (the paper does not say)
  normal_model: dashpot  # dashpot: hooke/stiffness, a viscous dashpot sets ε for every impact;
                         # hysteresis: LIGGGHTS hooke/hysteresis, no dashpot, a stiffer unloading line sets
                         # ε at v_0 (nearest to the paper's Walton-Braun law; decks/hysteresis.py, README)
  hysteresis_kmax: 3.0   # hysteresis: cap of the unloading stiffness, in k_n (LIGGGHTS kn2kcMax; > 1/ε²)
  lammps_pair: granular  # engine lammps: granular (pair granular, a damping per size-class pair) or hooke_history
                         # (the classic gran/hooke/history kernel: one damping, so disks.size_classes: 1)

silo:
  width: 15.0            # bottom size D [cm]
  gravity: 981.0         # g [cm/s^2]

time:
  dt_over_tcoll: 0.01    # time step as a fraction of t_coll = π sqrt(m_ave/κ)
  neighbor_skin: 0.2     # LIGGGHTS neighbour-list skin, in d_ave (costs time both ways; see the benchmark)
  calibrate_damping: false # true: each pair's γ_n gives ε for the discrete (velocity-Verlet) collision at this
                         # dt, averaged over where the contact starts within a step (README, "Speed against error")

protocol:
  jam_c: 8.0             # jam when v_max < v_0/c and no exit for c t_0 (t_0 = sqrt(d_ave/g), v_0 = g t_0)
  tap_amplitude: 0.6     # tap: silo displaced by A sin(2πνt) for half a period; A [cm]
  tap_frequency: 8.0     # ν [Hz]
  tap_moves: silo        # what the tap moves: the silo's walls (silo), every disk rigidly with the walls fixed (disks),
                         # or every disk given the tap's initial velocity 2πνA, the walls fixed (velocity)
  unjam: tap             # how a jam is broken: the tap, or `local`: an upward kick to the disks over the opening
  local_speed: 1.0       # local: the speed of the kick [v_0], added to each disk's velocity
  local_spread: 0.0      # local: each disk's kick is turned from the vertical by a uniform random angle in
                         # [-local_spread, local_spread] degrees, per disk and kick (0: straight up)
  local_margin: 2.5      # local: the block reaches this many d_ave beyond each edge of the opening, and from
  local_height: 4.5      # d_ave/2 below the bottom to this many d_ave above it (python -m postproc.stats.archregion on
                         # the jams of fast14_kn1e6 and fast14_kn4e5: every disk of 960 of 961 arches, R = 3.4-4.4)
  reinject_below: 1.3    # a disk is re-injected once its centre is this many d_ave below the bottom
  reinject_above: 5.5    # ... at this many d_ave above the surface of the packing
  relax_speed: 0.05      # the initial relaxation ends when v_max < relax_speed v_0
  initial_speed: 0.5     # r.m.s. of each velocity component on the initial grid, in v_0
  check_every: 0.1       # jam / re-injection checks every check_every t_0 of simulated time
  max_relax_time: 20.0   # [s] simulated; a packing that does not relax by then is an error
  max_time: 20000.0      # [s] simulated time limit of one run: reaching it is an error (never jams again?)
  max_overlap: 0.1       # a jammed configuration with a disk-disk overlap above this many d_ave is an error
  max_wall_overlap: 0.1  # ... or a disk-wall overlap (panels, the opening's edges) above this many d_ave
  max_speed: 50.0        # a disk faster than this many v_0 means the integration blew up: an error
  max_null_taps: 200     # more consecutive null avalanches than this: the silo never unjams, an error

sweep:
  R: [3.4, 3.5, 3.6, 3.7, 3.8, 3.9, 4.0, 4.1, 4.2, 4.3, 4.4, 4.5]  # hole size d_h / d_ave
  seeds: [1, 2, 3, 4]    # one run (initial packing and velocities) per seed and R
  avalanches: 250        # avalanches collected by each run (after the first discharge)
  segment_avalanches: 50 # a run is a chain of jobs of this many avalanches each, each continuing from
                         # the previous one's restart file: a killed sweep loses one segment at most

output:
  jam_dump_every: 1      # dump every k-th jammed configuration (positions, radii, velocities)

overhead:                # deck edits that change no physics (decks/overhead.py, PURE_OVERHEAD): the runs render
  cuts:                  # them and the physics hash does not; `snakemake --cores 2 cuts` prices each (docs/speed.md)
    liggghts: []
    lammps: [tap_constant]

analysis:
  histogram_bin: 4       # bin width of n(s) [disks]
  figure_R: 3.6          # R of the histogram and cumulative figures (nearest swept R is used)
  bootstrap: 200         # block-bootstrap replicates of the models' parameter intervals (postproc.stats.models)
  lr_sims: 100           # simulations of the likelihood ratio per rival model: P(the preferred model is wrong)
  variants_R: 3.6        # R of `snakemake variants`: each variant ledger (a preset with a `base`) against its base's
  variant_scans: [contact.kn, disks.n]  # ... and ⟨s⟩ against each of these knobs (κ [dyn/cm], N) over the variants
                         # that change only it: local exponents and a power law (postproc.stats.scan)

roles:                   # the presets the results pages (snakemake docs) and the engines benchmark are built around
  stated: fast14         # the paper's stated physics at the campaign's time step
  validation: paper      # the paper's own time step, against which `stated` is validated
  variants_base: fast    # the base of the modelling-choice variants
  best: published        # the search's best point, the physics that reproduces the paper

campaign:                # ./run campaign [--hours H] [--preset P] [--jobs J]: new runs (fresh seeds) whose
                         # avalanches accumulate in the committed ledger data/<preset>/, segment by segment
  preset: fast14         # what a plain `./run campaign` runs: validated against paper at R = 3.6 (2026-12-15)
  run_avalanches: 200    # avalanches of one run (one seed), a chain of segments
  segment_avalanches: 25 # avalanches per segment: what a kill can lose, and how often the ledger grows
  max_failures: 3        # failed segments in a row stop the campaign
  plans:                 # per preset: hole sizes R and the avalanches wanted at each (the R furthest
                         # below its target, relative to it, gets the next run)
    fast:                # the variants' base (issue 11), validated against paper at R = 3.6
      R: [3.6]
      target: 1000
    fast14:              # the campaign's preset: the paper's 1000 avalanches at every R (issue 8's
                         # milestone of 250 per R and 1000 at 3.6 was reached on 2026-12-16)
      R: [3.4, 3.5, 3.6, 3.7, 3.8, 3.9, 4.0, 4.1, 4.2, 4.3, 4.4, 4.5]
      target: 1000
    paper:               # the validation: paper-faithful avalanches at R = 3.6 to hold fast against
      R: [3.6]
      target: 300
      run_avalanches: 100
      segment_avalanches: 10
    fast_N1000: {R: [3.6], target: 300}   # issue 11: the variants, 300 each at R = 3.6 against fast's
    fast_N3000: {R: [3.6], target: 300}
    fast_gt0: {R: [3.6], target: 300}
    fast_gt1: {R: [3.6], target: 300}
    fast_kt2_7: {R: [3.6], target: 300}
    fast_kt1: {R: [3.6], target: 300}
    fast_kn4e5: {R: [3.6], target: 300}
    fast_kn1.3e6: {R: [3.6], target: 300}
    fast_kn1.3e7: {R: [3.6], target: 300}
    fast_kn4e7: {R: [3.6], target: 300}
    fast_wmu0.25: {R: [3.6], target: 300}
    fast_wmu0: {R: [3.6], target: 300}
    fast_hyst: {R: [3.6], target: 300}
    # the search for the paper's numbers, one data set per point (fast14's dt and damping)
    fast14_kn1e6: {R: [3.4, 3.9, 4.4], target: [300, 150, 300], run_avalanches: 150}
    fast14_kn4e5: {R: [3.4, 3.9, 4.4], target: [300, 150, 300], run_avalanches: 150}
    fast14_kn2e6: {R: [3.4, 3.9, 4.4], target: [300, 150, 200], run_avalanches: 100}
    fast14_kn1.2e6: {R: [3.4, 3.9, 4.4], target: [300, 150, 150], run_avalanches: 75}
    fast14_kn1.6e6: {R: [3.4, 3.9, 4.4], target: [300, 150, 150], run_avalanches: 75}
    fast14_kn2e6_wmu1: {R: [3.4], target: 300, run_avalanches: 75}    # R = 3.4 only: the walls did not move
    fast14_kn1.6e6_wmu1: {R: [3.4], target: 300, run_avalanches: 75}  # the nulls there (docs/results.md)
    fast14_kn2e6_tapdisks: {R: [3.4, 4.4], target: [300, 150], run_avalanches: 75}
    fast14_kn2e6_tapvelocity: {R: [3.4, 4.4], target: [300, 150], run_avalanches: 75}
    fast14_local: {R: [3.6, 4.2], target: 300, run_avalanches: 100}
    fast14_localspread: {R: [3.6, 4.2], target: 300, run_avalanches: 100}
    fast14_lammps: {R: [3.6, 4.2], target: [1000, 300], run_avalanches: 200}
    published:           # the search's best point at the paper's 12 R, and past them (docs/predictions.json holds
      R: [3.4, 3.5, 3.6, 3.7, 3.8, 3.9, 4.0, 4.1, 4.2, 4.3, 4.4, 4.5, 4.75, 5.0, 5.25]  # the models' ⟨s⟩
      target: [1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 200, 200, 100]  # there)
      run_avalanches: 50   # an avalanche at R = 5.0 costs about 200 core-s, so a segment of 10 ends within
      segment_avalanches: 10  # a session, and a session's end loses at most one segment per job
    quick:
      R: [2.6, 3.0, 3.4]
      target: 60
      run_avalanches: 20
      segment_avalanches: 5

presets:
  paper: {}              # the values above
  fast:                  # the paper's silo with dt = 0.1 t_coll: 6.4-7.9x fewer core-seconds per simulated
                         # second than `paper` (benchmark, 2026-12-12 idle and 2026-12-14 shared, R = 3.6);
                         # restitution over 16 contact phases +0.02 % (the one-phase scene's +3.7 % is its
                         # extreme phase), mean overlap and packing fraction near the runs' noise (4.7 %, 0.5 %);
                         # validated against `paper` at R = 3.6 (2026-12-15); the base of the variants, while
                         # the cheaper `fast14` is the campaign's preset
    time:
      dt_over_tcoll: 0.1
  fast14:                # the campaign's preset (validated 2026-12-15: <s> 1.078 ± 0.060 of paper's at R = 3.6, 1000
                         # against 310 avalanches, AD p 0.57): the largest step the config allows, 0.14 t_coll, with the
                         # damping calibrated so that the phase-averaged restitution is ε (+0.26 % without);
                         # 7.8-9.5x fewer core-seconds per simulated second than `paper` (benchmark, 2026-12-12
                         # uncalibrated idle, 2026-12-14 calibrated shared); mean overlap 0.5 %, packing 0.4 %
    time:
      dt_over_tcoll: 0.14
      calibrate_damping: true
  # What sets <s> (issue 11): one knob at a time from the campaign's preset, each a data set of its own.
  # The packing height first: it decides what every later avalanche costs.
  fast_N1000:            # N = 1000 disks: the packing about 1.25 D high instead of 2.5 D
    base: fast
    disks: {n: 1000}
  fast_N3000:            # N = 3000: about 3.75 D
    base: fast
    disks: {n: 3000}
  fast_gt0:              # no tangential damping while sticking (γ_t/γ_n = 0)
    base: fast
    contact: {gammat_over_gamman: 0.0}
  fast_gt1:              # γ_t = γ_n
    base: fast
    contact: {gammat_over_gamman: 1.0}
  fast_kt2_7:            # k_t/κ = 2/7: equal normal and tangential frequencies for solid spheres (the 3-D DEM habit)
    base: fast
    contact: {kt_over_kn: 0.285714}
  fast_kt1:              # k_t = κ (what LIGGGHTS' hooke and hooke/hysteresis laws use); the tangential
    base: fast           # oscillator is then sqrt(3) faster, and 0.1 t_coll is past the stability bound's
    contact: {kt_over_kn: 1.0}  # 0.4 (decks/params.py): dt 0.08 t_coll, the one other change
    time: {dt_over_tcoll: 0.08}
  fast_kn4e5:            # κ 10x softer (every κ variant keeps fast's dt/t_coll)
    base: fast
    contact: {kn: 4.0e+5}
    protocol:              # soft disks compress the 2000-disk packing: the first jams of two runs overlapped
      max_overlap: 0.25    # 0.107-0.120 d_ave pairwise and 0.105-0.118 d_ave on the walls (2026-12-15),
      max_wall_overlap: 0.25  # past the 0.1 bound; a blown-up integration still trips max_speed
  fast_kn1.3e6:          # κ x 10^-0.5
    base: fast
    contact: {kn: 1.264911e+6}
  fast_kn1.3e7:          # κ x 10^0.5: 1.8x the steps per simulated second of fast
    base: fast
    contact: {kn: 1.264911e+7}
  fast_kn4e7:            # κ 10x stiffer: 3.2x the steps per simulated second of fast
    base: fast
    contact: {kn: 4.0e+7}
  fast_wmu0.25:          # disk-wall friction 0.25 (the disks keep μ = 0.5)
    base: fast
    contact: {wall_friction: 0.25}
  fast_wmu0:             # frictionless walls
    base: fast
    contact: {wall_friction: 0.0}
  fast_hyst:             # hooke/hysteresis without a dashpot, ε at v_0 (the nearest LIGGGHTS law to the paper's
    base: fast           # Walton-Braun); it sets k_t = k_n, so k_t/κ = 1 and dt 0.08 t_coll as in fast_kt1,
    contact: {normal_model: hysteresis, kt_over_kn: 1.0}  # and γ_t = 0 (no dashpot to follow)
    time: {dt_over_tcoll: 0.08}
  # The search for the paper's numbers.  Each point is fast14 (its dt/t_coll and calibrated
  # damping) with one knob moved; κ first, since softer disks raise both ⟨s⟩ and the nulls (at R = 3.6).
  fast14_kn1e6:          # κ/4: the stiffness ratio κ d_ave/(m g) a mass σ π d² (a diameter taken for a radius) gives
    base: fast14
    contact: {kn: 1.0e+6}
    protocol:            # at R = 4.4 a jam after a 705-disk avalanche overlapped 0.104 d_ave pairwise, past 0.1;
      max_overlap: 0.2   # the bounds are not in the physics hash, and a blown-up integration still trips max_speed
      max_wall_overlap: 0.2
  fast14_kn2e6:          # κ/2: between fast14's growth of ⟨s⟩ over 3.4-4.4 (below the paper's) and κ/4's (above it);
    base: fast14         # the stiffness ratio of a contact made of the two disks' springs of κ in series
    contact: {kn: 2.0e+6}
    protocol:
      max_overlap: 0.2
      max_wall_overlap: 0.2
  fast14_kn1.2e6:        # κ/3.33: between κ/2 (growth of ⟨s⟩ met, nulls at 3.4 too few) and κ/4 (nulls nearer, growth
    base: fast14         # too large), where interpolating both in ln κ balances their deviations
    contact: {kn: 1.2e+6}
    protocol:
      max_overlap: 0.2
      max_wall_overlap: 0.2
  fast14_kn1.6e6:        # κ/2.5: between κ/2 (nulls at 3.4 too few) and κ/3.33 (growth of ⟨s⟩ too large), where
    base: fast14         # the nulls at 3.4 rise steeply
    contact: {kn: 1.6e+6}
    protocol:
      max_overlap: 0.2
      max_wall_overlap: 0.2
  published:             # the physics that reproduces the paper: fast14 at κ/3.08, 0.325 of the paper's stiffness
    base: fast14         # ratio, the search's point between κ/3.33 and κ/2.5 where the deviations interpolated in
    contact: {kn: 1.3e+6}  # ln κ meet every target (docs/results.md gives each point's deviations)
    protocol:
      max_overlap: 0.2
      max_wall_overlap: 0.2
  # A second knob, since κ alone meets no point's every target: κ/2 and κ/2.5 miss only the nulls at
  # R = 3.4, too few (docs/results.md).  The walls' friction is the paper's silence, and at fast's κ the
  # nulls at R = 3.6 rose with it (fast_wmu0, fast_wmu0.25 against fast: the variants table) while ⟨s⟩
  # stayed from 0.25 to 0.5: does a rougher opening edge hold more arches through the tap?
  fast14_kn2e6_wmu1:     # κ/2 with disk-wall friction 1.0 (the disks keep μ = 0.5)
    base: fast14_kn2e6
    contact: {wall_friction: 1.0}
  fast14_kn1.6e6_wmu1:   # κ/2.5 with disk-wall friction 1.0
    base: fast14_kn1.6e6
    contact: {wall_friction: 1.0}
  fast14_kn2e6_tapdisks: # κ/2 with the tap displacing every disk rigidly, the walls fixed: the reading of "the tap
    base: fast14_kn2e6   # moves the whole material in parallel" in which no disk-disk contact changes during it
    protocol: {tap_moves: disks}
  fast14_kn2e6_tapvelocity:  # κ/2 with the tap read as a velocity: every disk given the tap's initial 2πνA
    base: fast14_kn2e6       # upwards, the walls fixed, so that the material leaves the floor in parallel
    protocol: {tap_moves: velocity}
  fast14_local:          # the stated physics, its jams broken by an upward kick of v_0 to the disks over the
    base: fast14         # opening instead of the tap: does the protocol make the nulls and the small-s dip?
    protocol: {unjam: local}
  fast14_localspread:    # the local kick with each disk's direction its own, uniform within 90° of the vertical:
    base: fast14_local   # does a kick that shears the arch break it where the rigid upward one does not?  Each
                         # disk gets the same speed (kinetic energy) as fast14_local's, so a mean vy of 2/π v_0
    protocol: {local_spread: 90.0}
  fast14_lammps:         # the stated physics run by LAMMPS (templates/lammps.j2): are the avalanches the physics
    base: fast14         # or the engine?  Set against fast14 at R = 3.6 and 4.2
    engine: lammps
  fast14_kn4e5:          # κ/10
    base: fast14
    contact: {kn: 4.0e+5}
    protocol:            # as fast_kn4e5: the soft packing's first jams overlap past 0.1 d_ave
      max_overlap: 0.25
      max_wall_overlap: 0.25
  quick:                 # the default: a narrower (10 d_ave), softer silo so that the whole sweep takes minutes
    disks:
      n: 300
    silo:
      width: 5.0
    contact:
      kn: 4.0e+5
    time:
      dt_over_tcoll: 0.02
    protocol:
      max_time: 300.0
      max_wall_overlap: 0.2  # κ 10x softer than the paper's: the disk on the opening's edge under an arch
                             # overlaps it by up to 0.118 d_ave (measured, R = 2.8); the pairs stay below 0.1
    sweep:
      R: [2.6, 2.8, 3.0, 3.2, 3.4]
      seeds: [1, 2]
      avalanches: 60
      segment_avalanches: 30
    analysis:
      figure_R: 3.0
      bootstrap: 50
      lr_sims: 20
