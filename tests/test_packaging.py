"""The wheel and the sdist carry every file the package reads at run time.

The suite runs from an editable install, which reads data files from the source
tree and so cannot see one missing from the wheel; these tests build the real
artefacts and look inside. ``.ci/smoke`` then installs the wheel outside the
checkout and runs the README's smoke set.
"""

from __future__ import annotations

import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

import gustwing

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src"


def _package_files() -> set[str]:
    """Every file under src/gustwing that is not a build or cache artefact."""
    out = set()
    for p in (SRC / "gustwing").rglob("*"):
        rel = p.relative_to(SRC).as_posix()
        if p.is_file() and "__pycache__" not in rel and not rel.endswith(".pyc"):
            out.add(rel)
    return out


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    proc = subprocess.run(
        [sys.executable, "-m", "build", "--outdir", str(out), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return out


@pytest.mark.slow
def test_wheel_holds_every_package_file(dist: Path) -> None:
    (whl,) = dist.glob("gustwing-*.whl")
    inside = set(zipfile.ZipFile(whl).namelist())
    missing = sorted(_package_files() - inside)
    assert not missing, f"files under src/ that the wheel lacks: {missing}"
    # the data the built-in models read, named: the failure that prompted this test
    assert "gustwing/models/data/table2.toml" in inside


@pytest.mark.slow
def test_sdist_holds_every_package_file_and_the_readme(dist: Path) -> None:
    (sdist,) = dist.glob("gustwing-*.tar.gz")
    names = tarfile.open(sdist).getnames()
    top = names[0].split("/")[0]
    inside = {n.removeprefix(f"{top}/src/") for n in names if n.startswith(f"{top}/src/")}
    missing = sorted(_package_files() - inside)
    assert not missing, f"files under src/ that the sdist lacks: {missing}"
    assert f"{top}/README.md" in names and f"{top}/pyproject.toml" in names


@pytest.mark.slow
def test_metadata_version_is_the_package_version(dist: Path) -> None:
    (whl,) = dist.glob("gustwing-*.whl")
    assert whl.name.startswith(f"gustwing-{gustwing.__version__}-")
    z = zipfile.ZipFile(whl)
    (meta,) = [n for n in z.namelist() if n.endswith(".dist-info/METADATA")]
    text = z.read(meta).decode()
    assert f"\nVersion: {gustwing.__version__}\n" in text
    # the README is the long description, as Markdown (so that it renders)
    assert "Description-Content-Type: text/markdown" in text
    assert "# gustwing" in text


def test_version_flag_prints_the_package_version(capsys) -> None:
    from gustwing.cli import main

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"gustwing {gustwing.__version__}"
