"""Walk training (report Sec. 6.5): the evolution strategy, its init file, fitness functions and outputs.

Modules, one concept each:
- es: the (mu/rho, lambda)-ES (comma or plus selection) with self-adaptive step sizes, ask/tell, JSON state;
- init_file: the report's init file (its fields in its order, plus lambda: erratum 11);
- walk_genes: genes <-> the walk engine's parameters (player/motion/walk_params.py);
- sim_fitness: the simulator trial function (the player's MotionManager under sim.training_supervisor);
- evaluators: serial, process-pool and Ray backends running the trial function;
- robot_fitness: robot-in-the-loop trials over the dock, each with its own trial id;
- trainer: the training loop (checkpoint after every generation and every trial, resume, stop);
- output: output.txt, history.csv / history.json and the best walk.toml;
- cma_baseline: CMA-ES (pycma) on the same fitness, start, initial steps and budget, the benchmark's baseline.
"""
