"""Obstacle sources: systems whose output is the current set of obstacle primitives."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from erg_drake.obstacles.geometry import ObstacleSet


class StaticObstacleSource(LeafSystem):
    """Outputs a fixed set of walls, spheres and cylinders.

    .. pydrake_system::

        name: StaticObstacleSource
        output_ports:
        - obstacles
        - obstacles_vector

    `obstacles` is an abstract ObstacleSet (what the governor reads); `obstacles_vector`
    the same rows flattened (walls, spheres, cylinders) for logging.
    """

    def __init__(self, *, obstacles: ObstacleSet):
        super().__init__()
        self._obstacles = obstacles
        self.DeclareAbstractOutputPort(
            name="obstacles",
            alloc=lambda: AbstractValue.Make(ObstacleSet.empty()),
            calc=self._calc_obstacles,
            prerequisites_of_calc={self.nothing_ticket()},
        )
        self.DeclareVectorOutputPort(
            name="obstacles_vector",
            size=obstacles.flat().size,
            calc=lambda context, output: output.SetFromVector(self._obstacles.flat()),
            prerequisites_of_calc={self.nothing_ticket()},
        )

    @property
    def obstacles(self) -> ObstacleSet:
        return self._obstacles

    @property
    def obstacle_counts(self) -> tuple[int, int, int]:
        """(walls, spheres, cylinders) of the `obstacles` output."""
        return self._obstacles.counts

    @property
    def obstacle_regions(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """What each sphere and cylinder row is (STATIC; for the log and the judge)."""
        return self._obstacles.sphere_regions, self._obstacles.cylinder_regions

    @property
    def obstacle_people(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """Whose each row is: −1, nobody's."""
        _, ns, nc = self._obstacles.counts
        return (-1,) * ns, (-1,) * nc

    def _calc_obstacles(self, context, output):
        output.set_value(self._obstacles)
