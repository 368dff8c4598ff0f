"""A robot of one's own as a registered case: ``smcosim run --case kr16 --out DIR``.

Put this module in a package of your own and declare it in that package's pyproject.toml::

    [project.entry-points."smcosim.cases"]
    kr16 = "my_robot_case:CASE"

After ``pip install`` of that package, ``smcosim cases`` lists ``kr16`` and every command that
takes ``--case`` runs it. The robot is the KUKA KR 16-2 of tests/data (its URDF and task file).
"""

from __future__ import annotations

from pathlib import Path

from diagrams.cases.robot import robot_case
from diagrams.registry import Case

DATA = Path(__file__).resolve().parents[2] / "tests" / "data"
URDF, TASK = DATA / "kuka_kr16_2.urdf", DATA / "kuka_kr16_2.toml"


def case(t_max: float | None = None) -> Case:
    """The KR 16-2 case (``t_max``: give up after that many seconds; default the task's)."""
    return robot_case("kr16", URDF, TASK, "the Section 7 task on the KUKA KR 16-2 (6 joints)",
                      t_max=t_max)


CASE = case()
