#!/usr/bin/python3
"""compare_runs (apps/compare_runs.cc) on the stored DEM run and on a copy of
it whose radial index is 0.01 higher: the measures of the comparison stage
between two runs, and exit status 2 for bad input."""

import json
import pathlib
import subprocess
import sys
import tempfile
import unittest

EXECUTABLE, STORED_RUN = sys.argv[1], pathlib.Path(sys.argv[2])


def compare(*arguments):
    return subprocess.run([EXECUTABLE, *map(str, arguments)], capture_output=True, text=True)


class CompareRuns(unittest.TestCase):
    def test_an_index_higher_by_a_constant(self):
        with tempfile.TemporaryDirectory() as folder:
            lines = (STORED_RUN / "observables.csv").read_text().splitlines()
            names = [name.split(" [")[0] for name in lines[0].lstrip("# ").split(", ")]
            index = names.index("radial segregation index")
            shifted = pathlib.Path(folder) / "observables.csv"
            with open(shifted, "w") as out:
                out.write(lines[0] + "\n")
                for line in lines[1:]:
                    values = line.split(", ")
                    values[index] = repr(float(values[index]) + 0.01)
                    out.write(", ".join(values) + "\n")
            result = compare(STORED_RUN, folder)
        self.assertEqual(result.returncode, 0, result.stderr)
        measures = json.loads(result.stdout)
        # Same zone D, the index 0.01 above at every sample.
        self.assertAlmostEqual(measures["zone_D_gain_relative_difference"], 0.0, places=12)
        self.assertAlmostEqual(measures["radial_index_relative_l2_difference_to_final_mean"],
                               0.01 / measures["radial_index_final_mean_dem"], places=9)
        self.assertAlmostEqual(measures["radial_index_final_mean_continuum"] -
                               measures["radial_index_final_mean_dem"], 0.01, places=9)
        # The reference's own fluctuation about its trend, finite and positive.
        self.assertGreater(measures["radial_index_fluctuation_dem"], 0.0)
        self.assertAlmostEqual(measures["radial_index_relative_l2_floor"],
                               measures["radial_index_fluctuation_dem"] /
                               measures["radial_index_final_mean_dem"], places=12)

    def test_bad_input_is_exit_status_2(self):
        self.assertEqual(compare(STORED_RUN).returncode, 2)
        missing = compare(STORED_RUN, STORED_RUN / "no_such_folder")
        self.assertEqual(missing.returncode, 2)
        self.assertIn("no_such_folder", missing.stderr)
        without_columns = compare(STORED_RUN, STORED_RUN / "parameters.prm")
        self.assertEqual(without_columns.returncode, 2)

    def test_help_is_exit_status_0(self):
        result = compare("--help")
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("usage: compare_runs REFERENCE OTHER", result.stdout)

    def test_a_cell_that_is_not_a_number_is_named(self):
        with tempfile.TemporaryDirectory() as folder:
            lines = (STORED_RUN / "observables.csv").read_text().splitlines()
            values = lines[2].split(", ")
            values[1] = "0.0x5"
            broken = pathlib.Path(folder) / "observables.csv"
            broken.write_text("\n".join(lines[:2] + [", ".join(values)] + lines[3:]) + "\n")
            result = compare(STORED_RUN, broken)
        self.assertEqual(result.returncode, 2)
        self.assertIn(f"{broken}: line 3, column 2 (time): '", result.stderr)
        self.assertIn("0.0x5' is not a number", result.stderr)
        self.assertNotIn("stod", result.stderr)

    def test_a_truncated_row_is_refused(self):
        with tempfile.TemporaryDirectory() as folder:
            text = (STORED_RUN / "observables.csv").read_text()
            cut = pathlib.Path(folder) / "observables.csv"
            cut.write_text(text[: len(text) - len(text.splitlines()[-1]) // 2 - 1])
            result = compare(STORED_RUN, cut)
        self.assertEqual(result.returncode, 2)
        n_lines = len(text.splitlines())
        self.assertIn(f"{cut}: line {n_lines}:", result.stderr)
        self.assertIn("truncated row", result.stderr)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])
