#!/usr/bin/python3
"""The speed-accuracy study's measures on series with known answers
(bench/speed_accuracy.py): window means, zone-share errors, the radial
index's relative rms, the concentration fields' error, the Pareto front
and the cost model."""

import math
import pathlib
import sys
import tempfile
import unittest

import h5py
import numpy

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "bench"))
import speed_accuracy as study  # noqa: E402


def series(zone_d, index, rotations=None):
    rotations = rotations or [0.125 * i for i in range(17)]  # 0 to 2 rotations
    return {"rotations": rotations, "zone_D": [zone_d(t) for t in rotations],
            "radial_index": [index(t) for t in rotations]}


class Measures(unittest.TestCase):
    def test_window_mean_averages_the_quarter_rotation_before(self):
        s = series(lambda t: t, lambda t: 0)
        # samples at 0.875 and 1.0 lie in (0.75, 1.0]
        self.assertAlmostEqual(study.window_mean(s, "zone_D", 1.0), 0.9375)

    def test_zone_errors_are_percentage_points_at_the_chosen_rotations(self):
        reference = series(lambda t: 0.5, lambda t: 0.1 + 0.1 * t)
        shifted = series(lambda t: 0.52 if t < 1.5 else 0.47, lambda t: 0.1 + 0.1 * t)
        errors = study.errors_against(shifted, reference, [1.0, 2.0])
        self.assertAlmostEqual(errors["zone_error_pp"], 3.0)
        self.assertEqual(set(errors["zone_errors_pp"]), {"zone_D"})
        self.assertAlmostEqual(errors["radial_index_relative_rms"], 0.0)

    def test_radial_index_error_is_relative_to_the_reference(self):
        reference = series(lambda t: 0.5, lambda t: 0.2)
        doubled = series(lambda t: 0.5, lambda t: 0.4)
        self.assertAlmostEqual(
            study.errors_against(doubled, reference, [1.0])["radial_index_relative_rms"], 1.0)

    def test_pareto_front_keeps_the_points_nothing_beats(self):
        points = [(1, 5), (2, 3), (3, 4), (4, 1), (5, 1)]
        self.assertEqual(study.pareto(points), [0, 1, 3])

    def test_cost_model_recovers_a_power_law(self):
        records = [{"name": f"particles_{n}", "group": "particles", "value": n,
                    "series": {}, "cost_seconds": 2 * 3e-4 * n ** 1.3}
                   for n in (500, 2000, 4000)]
        records += [{"name": "seed_1", "group": "random seed", "value": 1, "series": {},
                     "cost_seconds": 2 * 3e-4 * 1000 ** 1.3},
                    {"name": "stiffness_1", "group": "stiffness", "value": 1.0, "series": {},
                     "cost_seconds": 7 * 2 * 3e-4 * 1000 ** 1.3}]
        model = study.cost_model(records, rotations=2, particles=1000, seeds=[1])
        self.assertAlmostEqual(model["exponent"], 1.3)
        self.assertAlmostEqual(model["seconds_per_rotation_at_1000"], 3e-4 * 1000 ** 1.3)
        self.assertAlmostEqual(model["seed_stiffness_factor"], 7.0)
        self.assertAlmostEqual(model["paper_hours_baseline_law"],
                               3e-4 * 50000 ** 1.3 * 20 / 3600)

    def test_contact_law_keeps_the_fraction_of_the_limit(self):
        # dt scales as 1 / sqrt(k), the damping as sqrt(k): the seed's law at scale 1
        sets = dict(a.split("=") for a in study.contact_law(1.0))
        self.assertEqual(float(sets["DEM/Normal stiffness"]), 100)
        self.assertAlmostEqual(float(sets["DEM/Time step"]), 4e-8)
        self.assertAlmostEqual(float(sets["DEM/Normal damping"]), 5e-5)


def snapshot(rotations, concentrations, fraction=None):
    """A fields snapshot as read_concentrations returns it."""
    c = numpy.array(concentrations, dtype=float)
    return (rotations, c, None if fraction is None else numpy.array(fraction, dtype=float))


class FieldError(unittest.TestCase):
    # Two classes at four nodes; the last node lies outside the bed.
    bed = [0.6, 0.6, 0.6, 0.0]
    mixed = [[0.5, 0.5, 0.5, 0.0], [0.5, 0.5, 0.5, 0.0]]

    def test_is_the_largest_rms_over_the_bed_of_the_classes_and_rotations(self):
        reference = [snapshot(1.0, self.mixed, self.bed), snapshot(2.0, self.mixed, self.bed)]
        # At rotation 2 class 0 is off by 0.3 at one of the three bed nodes (rms 0.3 / sqrt 3);
        # the node outside the bed differs by 1 and must not count.
        later = [[0.8, 0.5, 0.5, 1.0], [0.2, 0.5, 0.5, 0.0]]
        other = [snapshot(1.01, self.mixed, self.bed), snapshot(1.99, later, self.bed)]
        self.assertAlmostEqual(study.field_error(other, reference, [1.0, 2.0]), 0.3 / math.sqrt(3))
        self.assertAlmostEqual(study.field_error(other, reference, [1.0]), 0.0)

    def test_takes_the_bed_of_both_and_skips_what_the_other_lacks(self):
        reference = [snapshot(1.0, self.mixed, self.bed)]
        # The other's bed ends one node sooner; without a volume fraction
        # (the continuum's fields) only its non-finite values are skipped.
        other = [[0.5, 0.5, 0.9, 0.0], [0.5, 0.5, 0.1, 0.0]]
        self.assertAlmostEqual(study.field_error([snapshot(1.0, other, [0.6, 0.6, 0.1, 0])],
                                                 reference, [1.0]), 0.0)
        continuum = [[0.5, 0.5, math.nan, 0.0], [0.5, 0.6, math.nan, 0.0]]
        self.assertAlmostEqual(study.field_error([snapshot(1.0, continuum)], reference, [1.0]),
                               0.1 / math.sqrt(2))

    def test_refuses_other_grids_and_distant_snapshots(self):
        reference = [snapshot(1.0, self.mixed, self.bed)]
        self.assertIsNone(study.field_error([snapshot(1.0, [[0.5] * 3] * 2, [0.6] * 3)],
                                            reference, [1.0]))
        self.assertIsNone(study.field_error([snapshot(1.5, self.mixed, self.bed)], reference, [1.0]))

    def test_reads_the_snapshots_of_a_fields_file_in_time_order(self):
        with tempfile.TemporaryDirectory() as folder:
            path = pathlib.Path(folder) / "cross_section.h5"
            with h5py.File(path, "w") as fields:
                for name, rotations in (("snapshot_1", 2.0), ("snapshot_0", 1.0), ("average", 9)):
                    group = fields.create_group(name)
                    group.attrs["rotations"] = rotations
                    for k in (10, 2):  # classes sorted by number, not by name
                        group[f"concentration_class_{k}"] = numpy.full((2, 1, 3), k + rotations)
                    group["volume_fraction"] = numpy.full((2, 1, 3), 0.6)
            snapshots = study.read_concentrations(path)
        self.assertEqual([s[0] for s in snapshots], [1.0, 2.0])
        self.assertEqual(snapshots[0][1].shape, (2, 6))
        self.assertEqual(list(snapshots[1][1][:, 0]), [4.0, 12.0])
        self.assertEqual(snapshots[0][2].shape, (6,))


if __name__ == "__main__":
    unittest.main()
