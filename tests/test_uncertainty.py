"""Uncertainty studies: known Sobol' indices, agreement with the envelope, bad input refused."""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from sweeper import Configuration, find_critical_throttles
from sweeper.cli import main as cli_main
from sweeper.uncertainty import draw_design, load_samples, run_uncertainty, uncertainty_samples, uncertainty_spec

PI = math.pi

# Ishigami-Homma, A = 7, B = 0.1, x_i ~ U(-pi, pi): the closed forms of Ishigami & Homma (1990),
# as in SALib's test_functions.Ishigami (its docstring gives S1 = 0.3139, 0.4424, 0)
A, B = 7.0, 0.1
V1 = 0.5 * (1 + B * PI**4 / 5) ** 2
V2 = A**2 / 8
V13 = B**2 * PI**8 * (1 / 18 - 1 / 50)
VARIANCE = V1 + V2 + V13
ISHIGAMI_S1 = {"x1": V1 / VARIANCE, "x2": V2 / VARIANCE, "x3": 0.0}
ISHIGAMI_ST = {"x1": (V1 + V13) / VARIANCE, "x2": V2 / VARIANCE, "x3": V13 / VARIANCE}


def ishigami_spec(method="sobol", samples=1024):
    return uncertainty_spec({name: {"distribution": "uniform", "low": -PI, "high": PI} for name in ("x1", "x2", "x3")},
                            method=method, samples=samples, response="ishigami", seed=3)


def test_ishigami_through_the_pipeline_recovers_the_analytic_indices(tmp_path):
    assert ISHIGAMI_S1["x1"] == pytest.approx(0.3139, abs=1e-4) and ISHIGAMI_S1["x2"] == pytest.approx(0.4424, abs=1e-4)
    report = run_uncertainty(ishigami_spec(), tmp_path / "study", n_jobs=2, figures=False)
    assert report.n_samples == 1024 * 5
    sobol = pd.read_parquet(tmp_path / "study" / "sobol.parquet").set_index("parameter")
    for name in ("x1", "x2", "x3"):
        row = sobol.loc[name]
        assert abs(row["S1"] - ISHIGAMI_S1[name]) <= row["S1_conf"], (name, row["S1"], row["S1_conf"])
        assert abs(row["ST"] - ISHIGAMI_ST[name]) <= row["ST_conf"], (name, row["ST"], row["ST_conf"])
        assert 0 < row["S1_conf"] < 0.1 and 0 < row["ST_conf"] < 0.1
    assert "Most influential: `x1`" in (tmp_path / "study" / "summary.md").read_text()


def test_morris_screening_of_ishigami_ranks_x3_above_its_zero_first_order_index(tmp_path):
    run_uncertainty(ishigami_spec("morris", 100), tmp_path / "study", n_jobs=1, figures=False)
    morris = pd.read_parquet(tmp_path / "study" / "morris.parquet").set_index("parameter")
    assert np.all(np.isfinite(morris[["mu", "mu_star", "sigma", "mu_star_conf"]].to_numpy()))
    # x3 acts only through its interaction with x1: a large sigma, and mu* far from 0
    assert morris.loc["x3", "sigma"] > morris.loc["x3", "mu_star"] * 0.5
    assert morris.loc["x3", "mu_star"] > 1.0


CG = {"distribution": "normal", "mean": 10.0, "sd": 1.5, "low": 6.0, "high": 14.0}


def test_with_only_the_cg_height_uncertain_monte_carlo_is_the_envelope_mapped_through_its_distribution():
    spec = uncertainty_spec({"cg_height_above_axle_in": CG}, samples=120, seed=7, events=("liftoff",),
                            speeds_rpm=(450.0,))
    frame, design = uncertainty_samples(spec, n_jobs=1)
    heights = frame["cg_height_above_axle_in"].to_numpy()
    truncated = stats.truncnorm((6 - 10) / 1.5, (14 - 10) / 1.5, loc=10, scale=1.5)
    assert stats.kstest(heights, truncated.cdf).pvalue > 0.01
    assert np.array_equal(heights, design.values[:, 0])

    # the envelope at every order statistic of the heights, searched afresh: a higher CG lifts
    # a tire at a lower speed, so the k-th lowest critical speed is the envelope at the k-th highest CG
    speeds = np.sort(frame["liftoff_critical_commanded_axle_speed_rpm"].to_numpy())
    order = np.sort(heights)[::-1]
    picks = [int(q * (len(order) - 1)) for q in (0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0)]
    envelope = find_critical_throttles([Configuration("jturn", {"cg_height_above_axle_in": float(order[k])})
                                        for k in picks], events=("liftoff",)).envelope
    tolerance_rpm = spec.tolerance * 500.0
    assert np.all(np.abs(speeds[picks] - envelope["critical_commanded_axle_speed_rpm"].to_numpy(float))
                  <= tolerance_rpm)
    assert np.ptp(speeds) > 20  # the CG height matters: the check above is not about a constant
    # and each sample's row holds its own critical speed
    by_height = frame.set_index("cg_height_above_axle_in")["liftoff_critical_commanded_axle_speed_rpm"]
    assert np.all(np.abs(by_height.loc[order[picks]].to_numpy(float)
                         - envelope["critical_commanded_axle_speed_rpm"].to_numpy(float)) <= tolerance_rpm)


SMALL = {"cg_height_above_axle_in": CG,
         "tire_adhesion_coeff": {"distribution": "discrete", "values": [0.6, 0.8], "weights": [0.25, 0.75]}}


def test_monte_carlo_writes_the_probability_its_band_and_the_samples(tmp_path):
    spec = uncertainty_spec(SMALL, samples=40, seed=2, events=("liftoff", "overturn"), speeds_rpm=(450.0, 5000.0))
    report = run_uncertainty(spec, tmp_path / "mc", n_jobs=2, figures=True)
    out = tmp_path / "mc"
    samples, metadata = load_samples(out)
    assert len(samples) == 40 == metadata["n_samples"] and report.n_rollouts == samples["n_rollouts"].sum() > 0
    assert pd.read_parquet(out / "samples").shape == samples.shape
    found = samples["liftoff_outcome"] == "found"
    assert samples.loc[~found, "liftoff_critical_commanded_axle_speed_rpm"].isna().all()
    cdf = pd.read_parquet(out / "cdf.parquet")
    assert (cdf["ci_low"] <= cdf["probability"]).all() and (cdf["probability"] <= cdf["ci_high"]).all()
    assert (cdf["band_low"] <= cdf["probability"]).all() and (cdf["probability"] <= cdf["band_high"]).all()
    probabilities = pd.read_parquet(out / "probabilities.parquet").set_index(["event", "speed_rpm"])
    liftoff = probabilities.loc[("liftoff", 450.0)]
    expected = ((samples["liftoff_critical_commanded_axle_speed_rpm"] <= 450) | (
        samples["liftoff_outcome"] == "below_range")).sum()
    assert liftoff["n_events"] == expected and liftoff["probability"] == expected / 40
    assert liftoff["ci_low"] <= liftoff["probability"] <= liftoff["ci_high"]
    assert np.isnan(probabilities.loc[("liftoff", 5000.0), "probability"])  # above the search limit
    summary = (out / "summary.md").read_text()
    assert "P(lift-off at <= 450 rpm in the jturn) = " in summary
    assert (out / "figures" / "critical_speed_cdf.png").stat().st_size > 10_000


def test_rank_correlation_and_discrete_weights_are_sampled_as_asked():
    spec = uncertainty_spec({**SMALL, "chassis_mass_lbm": {"distribution": "lognormal", "median": 60, "sigma": 0.05}},
                            correlation={"parameters": ["chassis_mass_lbm", "cg_height_above_axle_in"],
                                         "rank_matrix": [[1.0, 0.6], [0.6, 1.0]]}, samples=20000, seed=5)
    values = draw_design(spec).values
    rho = stats.spearmanr(values[:, 2], values[:, 0]).statistic
    assert rho == pytest.approx(0.6, abs=0.02)
    assert abs(stats.spearmanr(values[:, 1], values[:, 0]).statistic) < 0.03
    assert np.mean(values[:, 1] == 0.6) == pytest.approx(0.25, abs=0.01)
    assert set(np.unique(values[:, 1])) == {0.6, 0.8}
    assert np.median(values[:, 2]) == pytest.approx(60, rel=0.003)
    assert np.array_equal(values, draw_design(spec).values)
    sobol = uncertainty_spec(SMALL, method="sobol", samples=64, seed=5)
    assert draw_design(sobol).values.shape == (64 * (2 + 2), 2)


def write_spec(tmp_path, text):
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


BASE = """
[uncertainty]
samples = 8
events = ["liftoff"]
"""


@pytest.mark.parametrize("body, field", [
    ("[parameters.cg_height_above_axle_in]\ndistribution = 'normal'\nmean = 10.0\nsd = -1.0\n",
     "parameters.cg_height_above_axle_in.sd"),
    ("[parameters.tire_stiffness_lbf_per_in]\ndistribution = 'uniform'\nlow = 20.0\nhigh = 10.0\n",
     "parameters.tire_stiffness_lbf_per_in.low"),
    ("[parameters.cg_height_above_axle_in]\ndistribution = 'normal'\nmean = 10.0\nsd = 1.0\nlow = 12.0\nhigh = 12.0\n",
     "parameters.cg_height_above_axle_in.low"),
    ("[parameters.tire_adhesion_coeff]\ndistribution = 'discrete'\nvalues = [0.6, 0.8]\nweights = [0.5, 0.6]\n",
     "parameters.tire_adhesion_coeff.weights"),
    ("[parameters.tire_stifness_lbf_per_in]\ndistribution = 'uniform'\nlow = 5.0\nhigh = 10.0\n",
     "parameters.tire_stifness_lbf_per_in"),
    ("[parameters.a_in]\ndistribution = 'uniform'\nlow = 5.0\nhigh = 10.0\n", "parameters.a_in"),
    ("[parameters.cg_height_above_axle_in]\ndistribution = 'uniform'\nlow = 8.0\nhigh = 12.0\n"
     "[parameters.chassis_mass_lbm]\ndistribution = 'uniform'\nlow = 55.0\nhigh = 65.0\n"
     "[parameters.tire_adhesion_coeff]\ndistribution = 'uniform'\nlow = 0.6\nhigh = 0.9\n"
     "[correlation]\nparameters = ['cg_height_above_axle_in', 'chassis_mass_lbm', 'tire_adhesion_coeff']\n"
     "rank_matrix = [[1.0, 0.9, -0.9], [0.9, 1.0, 0.9], [-0.9, 0.9, 1.0]]\n", "correlation.rank_matrix"),
    ("[parameters.tire_stiffness_lbf_per_in]\ndistribution = 'normal'\nmean = 10.0\nsd = 20.0\n",
     "tire_stiffness_lbf_per_in"),  # unphysical samples (negative stiffness): refused before running
])
def test_bad_input_is_refused_before_anything_runs_with_one_line_naming_the_field(tmp_path, capsys, body, field):
    spec = write_spec(tmp_path, BASE + body)
    out = tmp_path / "out"
    assert cli_main(["uncertainty", str(spec), "--out", str(out), "--quiet"]) == 2
    message = capsys.readouterr().err
    assert message.count("\n") == 1 and message.startswith("sweeper: error: ") and field in message, message
    assert not out.exists()


def test_a_sweep_folder_or_another_study_is_refused(tmp_path, capsys):
    spec = uncertainty_spec({"x1": {"distribution": "uniform", "low": -PI, "high": PI},
                             "x2": {"distribution": "uniform", "low": -PI, "high": PI},
                             "x3": {"distribution": "uniform", "low": -PI, "high": PI}},
                            response="ishigami", samples=32, seed=1)
    out = tmp_path / "study"
    first = run_uncertainty(spec, out, n_jobs=1, figures=False)
    again = run_uncertainty(spec, out, n_jobs=1, figures=False)
    assert (first.n_computed, again.n_computed, again.n_reused) == (32, 0, 32)
    other = uncertainty_spec(dict(spec.parameters), response="ishigami", samples=32, seed=2)
    with pytest.raises(ValueError, match="holds another study"):
        run_uncertainty(other, out, n_jobs=1)
    assert run_uncertainty(other, out, n_jobs=1, overwrite=True, figures=False).n_computed == 32
    sweep_folder = tmp_path / "sweep"
    sweep_folder.mkdir()
    (sweep_folder / "_sweep.json").write_text("{}")
    with pytest.raises(ValueError, match="holds a sweep's results"):
        run_uncertainty(spec, sweep_folder, n_jobs=1)


def test_the_spec_in_the_docs_reads(tmp_path):
    from sweeper.uncertainty import read_uncertainty_spec

    text = (Path(__file__).resolve().parents[1] / "docs" / "uncertainty.md").read_text()
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    spec = read_uncertainty_spec(write_spec(tmp_path, example))
    assert spec.parameter_names == ("cg_height_above_axle_in", "chassis_mass_lbm", "tire_adhesion_coeff")
    assert spec.correlation[0] == ("chassis_mass_lbm", "cg_height_above_axle_in")


@pytest.fixture(scope="module")
def probability_run(tmp_path_factory):
    """A quick run of the rollover_probability study; tests copy the folder to change it."""
    from studies import rollover_probability

    out = tmp_path_factory.mktemp("probability") / "study"
    assert rollover_probability.main(["--out", str(out), "--quick", "--jobs", "2"]) == 0
    return out


def test_rollover_probability_study_answers_in_words(probability_run):
    from matplotlib.image import imread

    from studies import rollover_probability

    tmp_path = probability_run
    summary = (tmp_path / "summary.md").read_text()
    assert "P(lift-off at <= 450 rpm in the jturn) = " in summary and "most influential: `" in summary
    for figure in ("monte_carlo/figures/critical_speed_cdf.png", "sobol/figures/sobol_indices.png",
                   "sobol/figures/critical_speed_vs_most_influential.png"):
        assert imread(tmp_path / figure).shape[0] > 300
    for name, distribution in rollover_probability.DEFAULT_UNCERTAINTY.items():
        assert distribution["reason"], name


def test_rollover_probability_outputs_carry_their_provenance(probability_run):
    import json

    from sweeper.sweeps.provenance import markdown_header, read_provenance

    out = probability_run
    manifest = json.loads((out / "_study.json").read_text())
    record = manifest["provenance"]
    assert manifest["study"] == record["made_by"] == "studies.rollover_probability"
    assert manifest["files"] == ["summary.md"] and manifest["folders"] == ["monte_carlo", "sobol"]
    assert record["arguments"] == {"maneuver": "jturn", "speed_rpm": 450.0, "samples": 32, "sobol_n": 8,
                                   "seed": 2026, "quick": True, "jobs": 2}
    tables = sorted(p.relative_to(out).as_posix() for p in out.rglob("*.parquet") if p.parent.name != "samples")
    assert tables == ["monte_carlo/cdf.parquet", "monte_carlo/distribution.parquet",
                      "monte_carlo/probabilities.parquet", "sobol/sobol.parquet"]
    for name in tables:
        assert read_provenance(out / name) == record, name
        assert len(pd.read_parquet(out / name)) > 0
    lines = (out / "summary.md").read_text().splitlines()
    assert lines[2:6] == markdown_header(record) and lines[6] == ""
    for study in ("monte_carlo", "sobol"):
        assert (out / study / "summary.md").read_text().splitlines()[2:6] == markdown_header(record)


def test_rollover_probability_refuses_a_folder_with_files_it_did_not_write(probability_run, tmp_path, capsys):
    import json
    import shutil

    from studies import rollover_probability

    (tmp_path / "someones.png").write_bytes(b"png")
    assert rollover_probability.main(["--out", str(tmp_path), "--quick"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds 'someones.png', which studies.rollover_probability did not write" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["someones.png"]
    # an uncertainty study's folder by `sweeper uncertainty` (not listed by this study), another study's folder
    bare = tmp_path / "bare"
    shutil.copytree(probability_run / "monte_carlo", bare / "monte_carlo")
    assert rollover_probability.main(["--out", str(bare), "--quick"]) == 2
    assert "holds 'monte_carlo/_uncertainty.json' and " in capsys.readouterr().err
    other = tmp_path / "other"
    other.mkdir()
    (other / "_study.json").write_text(json.dumps({"study": "studies.rollover_envelope", "files": []}))
    assert rollover_probability.main(["--out", str(other), "--quick"]) == 2
    assert "holds the outputs of 'studies.rollover_envelope', not 'studies.rollover_probability'" in \
        capsys.readouterr().err
    assert sorted(p.name for p in other.iterdir()) == ["_study.json"]


def test_rollover_probability_rerun_resumes_and_replaces_its_own_outputs(probability_run, tmp_path):
    import json
    import shutil

    from studies import rollover_probability
    from sweeper.sweeps.provenance import read_provenance

    out = tmp_path / "study"
    shutil.copytree(probability_run, out)
    # an earlier run's output this run does not write: listed, so it is the study's and is deleted
    manifest = json.loads((out / "_study.json").read_text())
    manifest["files"].append("figures/old.png")
    (out / "_study.json").write_text(json.dumps(manifest))
    (out / "figures").mkdir()
    (out / "figures" / "old.png").write_bytes(b"old")
    parts = {p: p.stat().st_ino for p in out.glob("*/samples/part-*.parquet")}
    assert len(parts) >= 2
    assert rollover_probability.main(["--out", str(out), "--quick", "--jobs", "1"]) == 0
    assert not (out / "figures").exists()
    assert {p: p.stat().st_ino for p in out.glob("*/samples/part-*.parquet")} == parts, "samples were redone"
    record = json.loads((out / "_study.json").read_text())["provenance"]
    assert record["arguments"]["jobs"] == 1 and read_provenance(out / "sobol" / "sobol.parquet") == record
    assert (out / "summary.md").read_text().count("made by: `studies.rollover_probability`") == 1


def test_sweeper_uncertainty_outputs_carry_their_provenance(tmp_path):
    from sweeper.sweeps.provenance import markdown_header, read_provenance

    spec = uncertainty_spec({"cg_height_above_axle_in": {"distribution": "uniform", "low": 8.0, "high": 12.0}},
                            samples=16, seed=3, events=("liftoff",), name="tiny")
    out = tmp_path / "study"
    run_uncertainty(spec, out, n_jobs=1, progress=False, figures=False)
    record = read_provenance(out / "probabilities.parquet")
    assert record["made_by"] == "sweeper uncertainty" and record["arguments"]["name"] == "tiny"
    assert record["arguments"]["spec_hash"] == load_samples(out)[1]["spec_hash"]
    assert record["model_variant"] == "thesis" and record["dt_s"] == spec.dt_s
    for name in ("distribution", "cdf"):
        assert read_provenance(out / f"{name}.parquet") == record
    lines = (out / "summary.md").read_text().splitlines()
    assert lines[0] == "# Uncertainty study `tiny`" and lines[2:6] == markdown_header(record)
