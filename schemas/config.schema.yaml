$schema: "https://json-schema.org/draft/2020-12/schema"
title: silo-jamming configuration
description: >
  Parameters of the 2-D silo discharge of G. Pérez, in cgs units. A preset
  (an entry of `presets`) overrides any subset of the sections; the merged
  result must satisfy this schema too.
type: object
additionalProperties: false
required: [preset, disks, contact, silo, time, protocol, sweep, output, analysis, presets]
properties:
  preset:
    type: string
    description: Name of the entry of `presets` the sweep runs.
    default: quick
  engine:
    enum: [liggghts, lammps]
    default: liggghts
    description: "The DEM program that runs the decks: LIGGGHTS 3.8 (`liggghts`) or LAMMPS with its GRANULAR package (`lmp`), both from Debian."
  disks:
    type: object
    additionalProperties: false
    properties:
      n: {type: integer, minimum: 1, default: 2000, description: "Number of disks N."}
      d_ave: {type: number, exclusiveMinimum: 0, default: 0.5, description: "Mean diameter d_ave [cm]."}
      delta_d: {type: number, minimum: 0, default: 0.05, description: "Maximum diameter deviation Δd [cm]; d = d_ave + xΔd, x ~ U[-1,1]."}
      density: {type: number, exclusiveMinimum: 0, default: 0.8, description: "Area density σ [g/cm^2]."}
      size_classes: {type: integer, minimum: 1, maximum: 64, default: 8, description: "Atom types the diameters are binned into for per-pair damping."}
  contact:
    type: object
    additionalProperties: false
    properties:
      kn: {type: number, exclusiveMinimum: 0, default: 4.0e+6, description: "Normal stiffness κ [dyn/cm]."}
      kt_over_kn: {type: number, exclusiveMinimum: 0, default: 0.333333, description: "Tangential stiffness k_t/κ (dimensionless)."}
      gammat_over_gamman: {type: number, minimum: 0, default: 0.5, description: "Tangential/normal damping rate ratio (dimensionless)."}
      friction: {type: number, minimum: 0, default: 0.5, description: "Coulomb friction coefficient μ."}
      restitution: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.9, description: "Normal restitution coefficient ε."}
      wall_friction: {type: [number, "null"], minimum: 0, default: null, description: "Disk-wall Coulomb friction; null: the disks' μ."}
      normal_model: {enum: [dashpot, hysteresis], default: dashpot, description: "dashpot: hooke/stiffness with a viscous dashpot giving ε; hysteresis: hooke/hysteresis without a dashpot, ε at v_0 from the unloading line (decks/hysteresis.py)."}
      hysteresis_kmax: {type: number, exclusiveMinimum: 1, default: 3.0, description: "hysteresis: the unloading stiffness's cap kn2kcMax, in units of the loading k_n; must exceed 1/ε²."}
      lammps_pair: {enum: [granular, hooke_history], default: granular, description: "engine lammps: the pair style of the disks. granular: pair granular hooke + linear_history, a damping per size-class pair; hooke_history: LAMMPS' classic gran/hooke/history kernel, one damping for every pair (disks.size_classes: 1), whose Coulomb cap counts the normal damping."}
  silo:
    type: object
    additionalProperties: false
    properties:
      width: {type: number, exclusiveMinimum: 0, default: 15.0, description: "Silo bottom size D [cm]."}
      gravity: {type: number, exclusiveMinimum: 0, default: 981.0, description: "Gravitational acceleration g [cm/s^2]."}
  time:
    type: object
    additionalProperties: false
    properties:
      dt_over_tcoll: {type: number, exclusiveMinimum: 0, default: 0.01, description: "Time step / t_coll, t_coll = π sqrt(m_ave/κ)."}
      calibrate_damping: {type: boolean, default: false, description: "Choose each pair's γ_n so that the velocity-Verlet collision, averaged over where the contact starts within a step, has restitution ε at this dt (instead of the continuous oscillator's γ_n)."}
      neighbor_skin: {type: number, exclusiveMinimum: 0, default: 0.2, description: "Neighbour-list skin, in d_ave."}
  protocol:
    type: object
    additionalProperties: false
    properties:
      jam_c: {type: number, exclusiveMinimum: 0, default: 8.0, description: "c of the jam criterion v_max < v_0/c and no exit for c t_0."}
      tap_amplitude: {type: number, exclusiveMinimum: 0, default: 0.6, description: "Tap amplitude A [cm]."}
      tap_frequency: {type: number, exclusiveMinimum: 0, default: 8.0, description: "Tap frequency ν [Hz]; the tap lasts half a period."}
      tap_moves: {enum: [silo, disks, velocity], default: silo, description: "What the tap moves: the silo's walls by A sin(2πνt), which the disks ride on; every disk rigidly by A sin(2πνt) with the walls fixed (the disks end it at their places moving at -2πνA); or every disk given the tap's initial velocity 2πνA upwards at its start, the walls fixed, then half a period free."}
      unjam: {enum: [tap, local], default: tap, description: "How a jam is broken: the tap, or `local`, an upward kick of local_speed added to every disk in a block over the opening."}
      local_speed: {type: number, exclusiveMinimum: 0, default: 1.0, description: "unjam local: the speed of the kick added to each kicked disk's velocity, in v_0."}
      local_margin: {type: number, minimum: 0, default: 2.5, description: "unjam local: the block reaches this many d_ave beyond each edge of the opening."}
      local_height: {type: number, exclusiveMinimum: 0, default: 4.5, description: "unjam local: the block reaches this many d_ave above the bottom."}
      local_spread: {type: number, minimum: 0, maximum: 180, default: 0, description: "unjam local: each kicked disk's direction is the vertical turned by an angle drawn uniformly in [-local_spread, local_spread] degrees, anew for every disk and every kick; 0 kicks every disk straight up."}
      reinject_below: {type: number, exclusiveMinimum: 0, default: 1.3, description: "Re-injection depth below the bottom, in d_ave."}
      reinject_above: {type: number, exclusiveMinimum: 0, default: 5.5, description: "Re-injection height above the packing surface, in d_ave."}
      relax_speed: {type: number, exclusiveMinimum: 0, default: 0.05, description: "Initial relaxation ends when v_max < relax_speed v_0."}
      initial_speed: {type: number, minimum: 0, default: 0.5, description: "R.m.s. initial velocity component on the grid, in v_0."}
      check_every: {type: number, exclusiveMinimum: 0, default: 0.1, description: "Interval of jam and re-injection checks, in t_0."}
      max_relax_time: {type: number, exclusiveMinimum: 0, default: 20.0, description: "Simulated time [s] allowed for the initial relaxation."}
      max_time: {type: number, exclusiveMinimum: 0, default: 20000.0, description: "Simulated time limit [s] of one run; reaching it is an error."}
      max_overlap: {type: number, exclusiveMinimum: 0, default: 0.1, description: "Largest disk-disk overlap allowed in a jammed configuration, in d_ave."}
      max_wall_overlap: {type: number, exclusiveMinimum: 0, default: 0.1, description: "Largest disk-wall overlap (panels and the opening's edges) allowed in a jammed configuration, in d_ave."}
      max_speed: {type: number, exclusiveMinimum: 0, default: 50.0, description: "Largest disk speed allowed, in v_0 (beyond: the integration blew up)."}
      max_null_taps: {type: integer, minimum: 1, default: 200, description: "Largest number of consecutive null avalanches (beyond: the silo never unjams)."}
  sweep:
    type: object
    additionalProperties: false
    properties:
      R:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0}
        default: [3.4, 3.5, 3.6, 3.7, 3.8, 3.9, 4.0, 4.1, 4.2, 4.3, 4.4, 4.5]
        description: "Hole sizes d_h/d_ave swept (two decimals at most)."
      seeds:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 1}
        default: [1, 2, 3, 4]
        description: "Seeds; one run per seed and R."
      avalanches: {type: integer, minimum: 1, default: 250, description: "Avalanches each run collects after the first discharge."}
      segment_avalanches: {type: integer, minimum: 1, default: 50, description: "Avalanches per segment: a run is a chain of jobs, each continuing from the previous one's restart file."}
  output:
    type: object
    additionalProperties: false
    properties:
      jam_dump_every: {type: integer, minimum: 1, default: 1, description: "Dump every k-th jammed configuration."}
  overhead:
    type: object
    additionalProperties: false
    default: {}
    description: "Edits of the deck that change no physics (decks.overhead.PURE_OVERHEAD), which the runs render and the physics hash does not."
    properties:
      cuts:
        type: object
        additionalProperties: false
        default: {}
        properties:
          liggghts: {type: array, items: {type: string}, uniqueItems: true, default: [], description: "The cuts LIGGGHTS' decks render."}
          lammps: {type: array, items: {type: string}, uniqueItems: true, default: [], description: "The cuts LAMMPS' decks render."}
  analysis:
    type: object
    additionalProperties: false
    properties:
      histogram_bin: {type: integer, minimum: 1, default: 4, description: "Bin width of n(s) [disks]."}
      figure_R: {type: number, exclusiveMinimum: 0, default: 3.6, description: "R shown in the histogram and cumulative figures."}
      bootstrap: {type: integer, minimum: 0, default: 200, description: "Block-bootstrap replicates of the models' parameter intervals (0: none)."}
      lr_sims: {type: integer, minimum: 0, default: 100, description: "Parametric-bootstrap simulations of the likelihood ratio per rival model (0: none)."}
      variants_R: {type: number, exclusiveMinimum: 0, default: 3.6, description: "R at which the variant data sets are set against their base (snakemake variants)."}
      variant_scans: {type: array, items: {type: string, pattern: "^[a-z_]+\\.[a-z_0-9]+$"}, default: [contact.kn, disks.n], description: "Physics keys (section.key) scanned by snakemake variants: ⟨s⟩ against each over the variants that change only it (postproc.stats.scan)."}
  roles:
    type: object
    additionalProperties: false
    description: "The presets that the results pages, the docs rule and the engines benchmark are built around."
    properties:
      stated: {type: string, default: fast14, description: "The paper's stated physics at the campaign's time step: the search's base and the README's second column."}
      validation: {type: string, default: paper, description: "The paper's own time step, against which `stated` is validated."}
      variants_base: {type: string, default: fast, description: "The base of the modelling-choice variants."}
      best: {type: string, default: published, description: "The search's best point: the physics that reproduces the paper."}
  campaign:
    type: object
    additionalProperties: false
    description: "./run campaign: independent runs that accumulate in the ledger data/<dataset>/ (README)."
    properties:
      preset: {type: string, default: fast, description: "The preset a plain `./run campaign` runs (its data set is data/<preset>/)."}
      run_avalanches: {type: integer, minimum: 1, default: 200, description: "Avalanches of one run (a chain of segments with one seed)."}
      segment_avalanches: {type: integer, minimum: 1, default: 25, description: "Avalanches per segment: what a kill can lose, and how often the ledger grows."}
      max_failures: {type: integer, minimum: 1, default: 3, description: "Failed segments in a row that stop the campaign."}
      plans:
        type: object
        default: {}
        description: "Per preset: the hole sizes to fill and the avalanches wanted at each."
        additionalProperties:
          type: object
          additionalProperties: false
          required: [R, target]
          properties:
            R:
              type: array
              minItems: 1
              uniqueItems: true
              items: {type: number, exclusiveMinimum: 0}
              description: "Hole sizes d_h/d_ave (two decimals at most)."
            target:
              description: "Avalanches wanted per R: one number for all, or one per entry of R."
              oneOf:
                - {type: integer, minimum: 1}
                - {type: array, minItems: 1, items: {type: integer, minimum: 1}}
            run_avalanches: {type: integer, minimum: 1, description: "Overrides campaign.run_avalanches for this preset."}
            segment_avalanches: {type: integer, minimum: 1, description: "Overrides campaign.segment_avalanches for this preset."}
            dataset:
              type: string
              pattern: "^[A-Za-z0-9][A-Za-z0-9._-]*$"
              description: "The ledger folder data/<dataset>/ of this preset's runs (default: the preset's name); ./run campaign --dataset overrides it."
  presets:
    type: object
    description: "Named overrides of the sections above."
    default: {paper: {}}
    additionalProperties:
      type: object
      additionalProperties: false
      properties:
        base: {type: string, description: "A preset whose overrides this one starts from (a variant of it)."}
        engine: {enum: [liggghts, lammps]}
        disks: {type: object}
        contact: {type: object}
        silo: {type: object}
        time: {type: object}
        protocol: {type: object}
        sweep: {type: object}
        output: {type: object}
        overhead: {type: object}
        analysis: {type: object}
