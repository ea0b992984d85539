"""The results folder: Parquet parts, metadata, damaged parts redone, folders refused."""

import json
import shutil

import pandas as pd
import pyarrow.parquet as pq
import pytest
from sweep_support import SMALL_GRID, SMALL_SETTINGS, assert_bit_identical

import kernels
from sweeper import RESULT_COLUMNS, load_results, run_sweep, sweep_spec, thesis_defaults
from sweeper.cli import main as cli_main
from sweeper.sweeps.storage import METADATA_KEY, SweepFolderError, scan_folder

PARTS = ["part-000000000000-000000000016.parquet", "part-000000000016-000000000032.parquet",
         "part-000000000032-000000000036.parquet"]


def small_spec(**changes):
    return sweep_spec(grid=SMALL_GRID, **{"chunk_size": 16, "name": "small", **SMALL_SETTINGS, **changes})


@pytest.fixture(scope="module")
def complete(tmp_path_factory):
    """A complete folder of the small sweep, and its table; tests copy the folder."""
    folder = tmp_path_factory.mktemp("complete") / "results"
    run_sweep(small_spec(), folder, n_jobs=1)
    return folder, load_results(folder)[0]


@pytest.fixture
def copy(complete, tmp_path):
    folder = tmp_path / "results"
    shutil.copytree(complete[0], folder)
    return folder


def test_folder_is_a_parquet_dataset_pandas_reads(complete):
    folder, table = complete
    assert sorted(p.name for p in folder.iterdir()) == [".lock", "_parts.sha256", "_sweep.json", *PARTS]
    assert_bit_identical(pd.read_parquet(folder), table)
    assert list(table.columns) == list(RESULT_COLUMNS)
    assert table["rollout_id"].tolist() == list(range(36))


def test_metadata_holds_spec_defaults_model_and_versions(complete):
    folder, _ = complete
    _, metadata = load_results(folder)
    assert metadata["spec"]["grid"]["peak_throttle"] == [0.8, 1.0, 1.2]
    assert metadata["spec"]["name"] == "small"
    assert metadata["vehicle_defaults"] == thesis_defaults()
    assert metadata["model_variant"].startswith("thesis")
    assert metadata["model_variant"] == "thesis" and metadata["integrator"] == "euler"
    assert metadata["dt_s"] == 0.001 and metadata["overturn_roll_deg"] == 90.0
    assert metadata["package_version"] == "0.1.0"
    assert metadata["kernel_sources_digest"] == kernels.SOURCES_DIGEST
    assert "git_commit" in metadata and metadata["n_rollouts"] == 36
    assert metadata["plans"]["short_cut"]["times_s"] == [0.0, 0.15, 0.3]
    in_part = json.loads(pq.read_schema(folder / PARTS[1]).metadata[METADATA_KEY])
    assert in_part == metadata


def test_truncated_part_is_detected_and_only_it_is_redone(copy, complete):
    damaged = copy / PARTS[1]
    damaged.write_bytes(damaged.read_bytes()[: damaged.stat().st_size // 2])
    scan = scan_folder(copy)
    assert [(p.path.name, p.problem.split(" (")[0]) for p in scan.damaged] == [(PARTS[1], "unreadable footer")]
    assert scan.n_done == 20
    untouched = (copy / PARTS[0]).stat().st_ino
    report = run_sweep(small_spec(), copy, n_jobs=1)
    assert report.damaged_parts == (PARTS[1],)
    assert (report.n_reused, report.n_computed) == (20, 16)
    assert (copy / PARTS[0]).stat().st_ino == untouched
    assert_bit_identical(load_results(copy)[0], complete[1])


def flip_bytes(path, n=8):
    """Invert ``n`` bytes in the middle of a Parquet file's column data (its footer intact)."""
    data = bytearray(path.read_bytes())
    footer_start = len(data) - 8 - int.from_bytes(data[-8:-4], "little")
    at = footer_start // 2
    data[at:at + n] = bytes(b ^ 0xFF for b in data[at:at + n])
    path.write_bytes(bytes(data))


def test_corrupted_bytes_inside_a_part_are_found_refused_and_redone(copy, complete, capsys):
    flip_bytes(copy / PARTS[0])
    assert pq.ParquetFile(copy / PARTS[0]).metadata.num_rows == 16, "the footer still reads"
    assert cli_main(["info", str(copy)]) == 0
    text = capsys.readouterr().out
    assert "2 complete, 1 damaged" in text and f"damaged: {PARTS[0]}: its bytes differ from the SHA-256" in text
    with pytest.raises(SweepFolderError, match=rf"{PARTS[0]}: its bytes differ from the SHA-256 .* run the same"):
        load_results(copy)
    untouched = (copy / PARTS[1]).stat().st_ino
    report = run_sweep(small_spec(), copy, n_jobs=1)
    assert report.damaged_parts == (PARTS[0],) and (report.n_reused, report.n_computed) == (20, 16)
    assert (copy / PARTS[1]).stat().st_ino == untouched
    assert_bit_identical(load_results(copy)[0], complete[1])
    assert scan_folder(copy).damaged == []


def test_a_part_without_a_recorded_checksum_is_redone(copy, complete):
    checksums = copy / "_parts.sha256"
    lines = checksums.read_text().splitlines()
    assert len(lines) == 3 and all(line.endswith(name) for line, name in zip(lines, PARTS))
    # the checksum file cut short, mid-line
    checksums.write_text("\n".join(lines[:2]) + "\n" + lines[2][:20])
    assert [p.path.name for p in scan_folder(copy).damaged] == [PARTS[2]]
    assert run_sweep(small_spec(), copy, n_jobs=1).damaged_parts == (PARTS[2],)
    assert len(checksums.read_text().splitlines()) == 3
    assert_bit_identical(load_results(copy)[0], complete[1])


def test_part_with_wrong_rows_is_detected(copy, complete):
    # a complete, readable file under the wrong name: row count and ids give it away
    shutil.copy(copy / PARTS[0], copy / PARTS[2])
    shutil.copy(copy / PARTS[2], copy / "part-000000000036-000000000052.parquet")
    problems = {p.path.name: p.problem for p in scan_folder(copy).damaged}
    assert problems[PARTS[2]] == "holds 16 rows, its name says 4"
    assert problems["part-000000000036-000000000052.parquet"] == "outside the sweep's 36 rollouts"
    shutil.copy(copy / PARTS[0], copy / PARTS[1])
    assert scan_folder(copy).damaged[0].problem == "its rollout ids do not match its name"
    run_sweep(small_spec(), copy, n_jobs=1)
    assert_bit_identical(load_results(copy)[0], complete[1])


def test_leftover_temporary_file_is_ignored_then_removed(copy, complete):
    (copy / PARTS[2]).unlink()
    leftover = copy / f".{PARTS[2]}.tmp-12345"
    leftover.write_bytes(b"PAR1 half a file")
    assert len(pd.read_parquet(copy)) == 32
    with pytest.raises(SweepFolderError, match="holds 32 of 36 rollouts"):
        load_results(copy)
    partial, _ = load_results(copy, allow_partial=True)
    assert partial["rollout_id"].tolist() == list(range(32))
    run_sweep(small_spec(), copy, n_jobs=1)
    assert not leftover.exists()
    assert_bit_identical(load_results(copy)[0], complete[1])


def test_resume_with_another_chunk_size_fills_only_the_gap(copy, complete):
    (copy / PARTS[1]).unlink()
    report = run_sweep(small_spec(chunk_size=5), copy, n_jobs=2)
    assert (report.n_reused, report.n_computed) == (20, 16)
    names = sorted(p.name for p in copy.glob("part-*"))
    assert names[1:5] == ["part-000000000016-000000000020.parquet", "part-000000000020-000000000025.parquet",
                          "part-000000000025-000000000030.parquet", "part-000000000030-000000000032.parquet"]
    assert_bit_identical(load_results(copy)[0], complete[1])


def test_another_spec_is_refused_unless_overwrite(copy):
    before = {p.name: p.stat().st_mtime_ns for p in copy.iterdir()}
    renamed = small_spec(name="other", overturn_roll_deg=80.0)
    with pytest.raises(SweepFolderError, match=r"holds results of another spec \('small'.*'other'.*--overwrite"):
        run_sweep(renamed, copy, n_jobs=1)
    other = small_spec(dt_s=0.0005, name="other")
    with pytest.raises(SweepFolderError, match=r"computed with dt_s 0.001; this sweep uses 0.0005\. Use --overwrite"):
        run_sweep(other, copy, n_jobs=1)
    rk4 = small_spec(integrator="rk4")
    with pytest.raises(SweepFolderError, match=r"computed with integrator 'euler'; this sweep uses 'rk4'"):
        run_sweep(rk4, copy, n_jobs=1)
    assert {p.name: p.stat().st_mtime_ns for p in copy.iterdir()} == before
    run_sweep(other, copy, n_jobs=1, overwrite=True)
    table, metadata = load_results(copy)
    assert metadata["spec"]["name"] == "other" and metadata["dt_s"] == 0.0005 and len(table) == 36


def test_results_of_other_kernel_sources_are_refused(copy):
    manifest = copy / "_sweep.json"
    metadata = json.loads(manifest.read_text())
    metadata["kernel_sources_digest"] = "0123456789abcdef"
    manifest.write_text(json.dumps(metadata))
    with pytest.raises(SweepFolderError, match="other kernel sources .* mix two kernel versions"):
        run_sweep(small_spec(), copy, n_jobs=1)


def test_folder_with_foreign_files_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(SweepFolderError, match=r"holds files that are not a sweep's \(notes.txt\)"):
        run_sweep(small_spec(), tmp_path, n_jobs=1, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_info_reports_counts_statuses_and_spec(copy, capsys):
    (copy / PARTS[2]).unlink()
    assert cli_main(["info", str(copy)]) == 0
    text = capsys.readouterr().out
    assert "36 in the spec, 32 done (88.9%), 4 missing" in text
    assert "spec hash" in text and "euler" in text and '"short_cut"' in text
    assert cli_main(["info", str(copy), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["n_done"] == 32 and sum(info["status_counts"].values()) == 32
    assert info["metadata"]["spec"]["name"] == "small"
