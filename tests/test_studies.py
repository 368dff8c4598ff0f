"""The two Section 7 studies of docs/sweeps.md at reduced size, and the blocks they need: the
perturbed plant (payload on link 6, scaled friction) and the noisy sensor."""

from __future__ import annotations

import importlib.util
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from blocks import NoisyZeroOrderHold, ParameterError, ZeroOrderHold
from blocks.robot import DHLink, PerturbedRobotPlant, RobotPlant, SerialChain
from diagrams.cases.section7 import PUMA560_TABLE, Section7Params, puma560
from diagrams.sweep import read_table, run_sweep

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def load_example(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def chain_with(link6: dict | None = None, scale_B: float = 1.0, scale_Tc: float = 1.0):
    rows = [dict(r) for r in PUMA560_TABLE]
    for r in rows:
        r["B"] *= scale_B
        r["Tc"] = tuple(scale_Tc * np.asarray(r["Tc"]))
    if link6:
        rows[5].update(link6)
    return SerialChain([DHLink(**r) for r in rows], name="variant")


def derivatives(a, b, k: int = 4) -> float:
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(k):
        x, tau = rng.normal(size=12), rng.normal(size=6) * 5
        da, db = a.derivative(0, x, a.input_tuple(tau)), b.derivative(0, x, b.input_tuple(tau))
        worst = max(worst, np.abs(da - db).max())
    return worst


# ------------------------------------------------------------------------------ the blocks
@pytest.fixture(scope="module")
def perturbed():
    return PerturbedRobotPlant(puma560())


def test_unperturbed_plant_is_the_nominal_plant(perturbed):
    perturbed.set_perturbation(payload_mass=0.0, payload_inertia=[0.0] * 6, viscous_scale=1.0,
                               coulomb_scale=1.0)
    assert derivatives(perturbed, RobotPlant(puma560())) < 1e-12


def test_payload_equal_to_link6_doubles_link6(perturbed):
    l6 = PUMA560_TABLE[5]
    perturbed.set_perturbation(payload_mass=l6["m"], payload_com=l6["r"],
                               payload_inertia=l6["I"])
    ref = RobotPlant(chain_with({"m": 2 * l6["m"], "I": tuple(2 * np.asarray(l6["I"]))}))
    assert derivatives(perturbed, ref) < 1e-10
    perturbed.set_perturbation(payload_mass=0.0, payload_inertia=[0.0] * 6)


def test_friction_scales_are_the_chain_with_scaled_friction(perturbed):
    perturbed.set_perturbation(viscous_scale=2.0, coulomb_scale=0.5)
    assert derivatives(perturbed, RobotPlant(chain_with(scale_B=2.0, scale_Tc=0.5))) < 1e-10
    perturbed.set_perturbation(viscous_scale=1.0, coulomb_scale=1.0)


@pytest.mark.parametrize("kw, names", [
    (dict(payload_mass=-1.0), "'payload_mass'"), (dict(viscous_scale=True), "'viscous_scale'"),
    (dict(payload_inertia=[-1.0, 0, 0, 0, 0, 0]), "'payload_inertia'"),
    (dict(payload_com=[0.0, 0.0]), "payload_com"), (dict(payload_size=1.0), "payload_size"),
])
def test_bad_perturbations_are_named(perturbed, kw, names):
    with pytest.raises(ParameterError, match=names):
        perturbed.set_perturbation(**kw)


def test_noisy_sensor_is_seeded_and_restarts_each_run():
    from blocks import TimeFunction
    from diagrams import Diagram, Simulator

    def run(sensor):
        d = Diagram("s")
        d.add(src=TimeFunction(lambda t: [np.sin(t), 0.0], n=2), sensor=sensor)
        d.connect("src.y", "sensor.u")
        return Simulator(d, progress=False).run(2.0)["sensor.y"]

    clean = run(ZeroOrderHold(2, period=0.01))
    noisy = NoisyZeroOrderHold(2, period=0.01, std=[0.1, 0.01], seed=5)
    a, b = run(noisy), run(noisy)
    np.testing.assert_array_equal(a, b)  # each run starts the same sequence
    e = a - clean
    assert abs(e[:, 0].std() - 0.1) < 0.02 and abs(e[:, 1].std() - 0.01) < 0.002
    noisy.seed = 6
    assert not np.array_equal(run(noisy), a)
    np.testing.assert_array_equal(run(NoisyZeroOrderHold(2, period=0.01, std=0.0)), clean)
    with pytest.raises(ParameterError, match="'std'"):
        NoisyZeroOrderHold(2, period=0.01, std=-1.0)


def test_noisy_sensor_compiled_draws_the_same_noise():
    """Compiled, the noise is a stream drawn from the seed at each run: the interpreted
    numbers exactly, for two sensors at two periods, across chunks and a new seed."""
    from blocks import TimeFunction
    from blocks.core import NotTraceableError
    from blocks.symbolic import check_traceable
    from diagrams import Diagram, Simulator
    from diagrams.compiled import CompiledSimulator

    d = Diagram("s")
    d.add(src=TimeFunction(lambda t: [np.sin(t), 0.0], n=2),
          fast=NoisyZeroOrderHold(2, period=0.01, std=[0.1, 0.01], seed=5),
          slow=NoisyZeroOrderHold(2, period=0.03, std=0.2, seed=9))
    d.connect("src.y", "fast.u")
    d.connect("fast.y", "slow.u")
    sim = CompiledSimulator(d, progress=False, chunk_ticks=50)
    for seed in (5, 6):
        d.blocks["fast"].seed = seed
        got, want = sim.run(2.0), Simulator(d, progress=False).run(2.0)
        for n in want.names:
            np.testing.assert_array_equal(got[n], want[n])
        assert np.abs(got["fast.y"] - got["src.y"]).max() > 0.1  # noise there
    with pytest.raises(NotTraceableError, match="'fast'.*stream"):
        check_traceable(d.blocks["fast"])


# ------------------------------------------------------------------------------ the studies
def test_gain_study_point_equals_a_fresh_build_of_its_parameters():
    """The study sets the amplitudes on a diagram built once; same run as building anew."""
    from diagrams.cases.section7.case_study import run_case_study
    from diagrams.cases.section7.studies import GainStudy

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study = GainStudy(t_max=0.8, mode="interpreted")
        study({"u_SMp": 0.05, "u_SMb": 50.0}, 0)  # another point first, on the same diagram
        got = study({"u_SMp": 0.3, "u_SMb": 2.0}, 0)
        ref = run_case_study(Section7Params(u_SMp=0.3, u_SMb=2.0), t_max=0.8, cache=False,
                             mode="interpreted")
    mine = {k: v for k, v in got.summary.items() if k != "study"}
    assert json.dumps(mine, default=str) == json.dumps(ref.summary, default=str)
    np.testing.assert_array_equal(got.results["robot.q"], ref.results["robot.q"])


def _metrics_close(a, b, tol=1e-9):
    """Two sweep tables with the same points: every metric column equal to ``tol``
    (relative; NaN where the other is NaN)."""
    assert list(a.point) == list(b.point) and (a.status == "ok").all() and (
        b.status == "ok").all()
    cols = [c for c in a.columns if c.startswith(("study.", "tracking_error", "t_finish"))]
    assert len(cols) >= 5
    for c in cols:
        x, y = a[c].to_numpy(float), b[c].to_numpy(float)
        assert np.array_equal(np.isnan(x), np.isnan(y)), c
        ok = ~np.isnan(x)
        assert (np.abs(x[ok] - y[ok]) <= tol * np.maximum(1e-300, np.abs(y[ok]))).all(), c


@pytest.mark.parametrize("target, grid, fixed", [
    ("GainStudy", {"u_SMp": [0.1, 0.3], "u_SMb": [2.0, 20.0]}, {}),
    ("RobustnessStudy", {"payload_mass": [0.0, 0.8], "coulomb_scale": [1.0, 1.6]},
     {"noise_q": 2e-4, "noise_qd": 2e-3}),
])
def test_studies_compiled_give_the_interpreted_table(tmp_path, target, grid, fixed):
    """The studies run compiled (tunable amplitudes / plant theta, noise as a seeded stream):
    the same table as the interpreted runs, every metric to 1e-9, on 1.5 s runs (the PCA and
    RRS constraints are active from 0.45 s). In some perturbed runs three RRS side planes get
    active at once by 1.5 s, more than the two degrees of redundancy: their gradients are
    dependent, and the compiled eq (30) says so as the numeric one does (no fallback), while
    the exact bound is defined in both."""
    from diagrams.sweep import SweepSpec

    metrics = ["t_finish", "tracking_error_after.max", "tracking_error_after.rms",
               "study.max_violation_pca", "study.max_violation_rrs", "study.u_plus_pca",
               "study.u_plus_rrs", "study.bounds_held",
               "study.chattering_pca_total_variation_per_s",
               "study.chattering_rrs_total_variation_per_s",
               "study.chattering_rrs_switching_per_s", "study.u_plus_rrs_exact",
               "study.exact_held_rrs", "study.compiled"]
    tables = {}
    for mode in ("compiled", "interpreted"):
        spec = SweepSpec(f"diagrams.cases.section7.studies:{target}", grid=grid,
                         fixed={"t_max": 1.5, "mode": mode, **fixed}, metrics=metrics,
                         seed=7)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            run_sweep(spec, tmp_path / mode, workers=0, progress=False)
        tables[mode] = read_table(tmp_path / mode)
    comp, interp = tables["compiled"], tables["interpreted"]
    assert (interp["study.compiled"] == 0).all() and (comp["study.compiled"] == 1).all()
    # three side planes at once (RobustnessStudy): eq (30) is undefined there, the exact bound
    # is not (its h = 3 closed form, compiled as numeric: u_plus_rrs_exact to 1e-9 below);
    # the runs warn alike
    assert list(comp.warnings) == list(interp.warnings)
    _metrics_close(comp.drop(columns="study.compiled"), interp.drop(columns="study.compiled"))
    varied = ["tracking_error_after.max", "study.chattering_rrs_total_variation_per_s"]
    assert tables["compiled"][varied].nunique().min() > 1  # the points differ
    assert list(tables["compiled"].seed) == list(tables["interpreted"].seed)


def test_study_point_beyond_the_compiled_bound_runs_interpreted():
    """A compiled run stopped by a non-finite u+ bound (active constraints between three and
    the rank, beyond the compiled closed forms) runs again interpreted, and says so."""
    from diagrams.cases.section7.studies import GainStudy
    from diagrams.compiled.run import non_finite_output
    from diagrams.errors import NonFiniteValueError

    study = GainStudy(t_max=0.6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ok = study({"u_SMp": 0.2}, 0)
    model, sim = study._models[0.0005]
    assert ok.summary["study"]["compiled"] == 1.0

    def stops(*args, block="pca.law", port="pca.law.bound", **kwargs):  # the engine's error
        raise non_finite_output(model.diagram.blocks["pca"].blocks["law"] if block == "pca.law"
                                else model.diagram.blocks["robot"], block, port, 0.5)

    sim.sim.run = stops
    with pytest.warns(RuntimeWarning, match="'pca.law.bound'.*this point ran interpreted"):
        again = study({"u_SMp": 0.2}, 0)
    assert again.summary["study"]["compiled"] == 0.0
    for key in ("t_finish", "tracking_error_after"):
        assert again.summary[key] == pytest.approx(ok.summary[key], rel=1e-9)
    sim.sim.run = lambda *a, **k: stops(block="robot", port="robot.q")
    with pytest.raises(NonFiniteValueError, match="robot.q"):  # any other: raised
        study({"u_SMp": 0.2}, 0)


def test_gain_study_example_reduced(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        nums = load_example("sweep_gain_study").main(tmp_path / "sweep", tmp_path, reduced=True,
                                                    workers=0)
    df = read_table(tmp_path / "sweep")
    assert (tmp_path / "sweep_gain_study.png").stat().st_size > 20_000
    assert nums["points"] == 4 and nums["failed"] == 0
    entry = nums["T_s=0.0005"]
    for col in ("tracking_error_after.max", "study.max_violation",
                "study.chattering_pca_total_variation_per_s"):
        m = entry[col]
        assert m["u_SMp"] == [0.05, 0.15] and m["u_SMb"] == [5.0, 125.0]
        for i, ub in enumerate(m["u_SMb"]):
            for j, up in enumerate(m["u_SMp"]):
                row = df[(df.u_SMp == up) & (df.u_SMb == ub)]
                assert m["values"][i][j] == row[col].item()
    assert entry["u_plus_pca_median"] == df["study.u_plus_pca"].median() > 0
    # the exact bound drawn beside eq (22)/(30): the medians of its column
    for box in ("pca", "rrs"):
        assert entry[f"u_plus_{box}_exact_median"] == df[f"study.u_plus_{box}_exact"].median()
    assert (df["study.u_plus_pca_exact"] <= df["study.u_plus_pca"] * (1 + 1e-9)).all()
    # the RRS amplitude acts: f_RR varies more with the larger amplitude
    tv = entry["study.chattering_rrs_total_variation_per_s"]["values"]
    assert tv[1][0] > tv[0][0] and tv[1][1] > tv[0][1]


def test_robustness_example_reduced_and_a_worst_run_reruns_alone(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ex = load_example("sweep_robustness")
        nums = ex.main(tmp_path / "sweep", tmp_path, reduced=True, workers=0)
    df = read_table(tmp_path / "sweep")
    assert (tmp_path / "sweep_robustness.png").stat().st_size > 20_000
    assert nums["runs"] == 4 and nums["ok"] == 4
    assert nums["fraction_every_bound_held"] == (df["study.bounds_held"] == 1.0).mean()
    assert len({tuple(np.round(v, 12)) for v in df.dq0}) == 4  # each run its own initial error
    assert df.payload_mass.between(0.0, 1.0).all() and df.payload_mass.nunique() == 4
    errs = [w["tracking_error_after.max"] for w in nums["worst"]]
    unknown = int(df["tracking_error_after.max"].isna().sum())  # never below 1 mm: worst
    assert nums["runs_with_error_unknown"] == unknown and all(np.isnan(errs[:unknown]))
    assert errs[unknown:] == sorted(df["tracking_error_after.max"].dropna(), reverse=True)
    worst = nums["worst"][0]
    from diagrams.cases.section7.study_figures import spec_path
    from diagrams.sweep import SweepSpec

    spec = SweepSpec.from_toml(spec_path("robustness"))
    spec.samples, spec.fixed = 4, {**spec.fixed, "t_max": 1.5}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = run_sweep(spec, tmp_path / "alone", workers=0, only=[worst["point"]])
    alone = read_table(tmp_path / "alone")
    assert rep.ran == 1 and alone.seed.item() == worst["seed"]
    np.testing.assert_array_equal(alone["tracking_error_after.max"].item(),
                                  worst["tracking_error_after.max"])
    assert alone["study.max_violation"].item() == worst["study.max_violation"]
