"""Everything that runs the paper's studies and the kit's own: sizes, runners, sweeps, claims, reproduction.

    profiles        named sizes ("quick", "paper", "colregs"): a training run, the experiments, the notebooks
    training_run    `python -m rivernav train --profile NAME`: train, ship the best validated weights, evaluate
    planner_runs    the planner comparison (in order, or as Dask tasks) and MEO-BIT*'s thread speed-up
    navigation_runs hybrid vs planner-only vs DQN-only among moving traffic; the fusion tuning
    episode_sweeps  navigation sweeps on the Dask engine (`rivernav.sweeps.engine`): a grid, seeded episodes
    energy_sweeps   claim 1 over many start-goal pairs on the engine, and their saving summary
    named_sweeps    the sweeps `python -m rivernav sweep NAME` runs, and the energy sweeps, by name
    sweep_command   the `sweep` subcommand
    compare         navigators' success in a sweep table, compared by `rivernav.stats`
    shipped         measured sweep tables shipped in data/sweeps/
    claims          each claim the kit tests: one declaration on its verdict rule (`claims()`, `claim_entry`)
    seed_stats      claim 4 over ten training seeds, the rliable way
    comparison      who should avoid the traffic (issue 23): the `comparison` sweep's reading
    reproduce       every notebook through papermill with a profile's parameters; the report

The statistics of counts live in `rivernav.stats` (below the studies: the COLREG runs and the teaching
figures use them too) and the sweep engine in `rivernav.sweeps`. Nothing is imported here, so importing
one module (notebooks import `reproduce` first) pays for that module alone.
"""
