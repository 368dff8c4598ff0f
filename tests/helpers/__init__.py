"""What test modules share: every helper more than one test module uses lives here (or is a
fixture in tests/conftest.py), so that no test module imports another test module or a
conftest (`tests/test_architecture.py` checks it). Imported as ``helpers.NAME`` (pytest puts
tests/ on ``sys.path``; a child process or a ``--diagram`` string reaches them as
``tests.helpers.NAME`` from the repository root).

- `reference`: the issue-2 reference diagram and its exact sampled-data solution;
- `processes`: running a command in a child (Ctrl-C to it) and what it left behind;
- `logs`: two runs' logs compared; `events`: the bouncing ball's impacts;
- `casadi_functions`: a CasADi function big enough to be compiled;
- `fmu_diagrams`: the diagrams the FMU-export tests export;
- `imports`: which test modules a test file imports (the check of that rule);
- `libcosim_loop`: libcosim running FMUs; `numpy_puma`: the PUMA-560's kinematics in NumPy;
- `seeing`: the SHA-256 a drawing says it was drawn from; `summary_tolerance`: comparing two
  Section 7 summaries; `section7_summary_run`: a child process writing one.
"""
