"""The vpsim Python module (tools/python) against the vpsim command.

    module_test.py --vpsim build/tools/vpsim --work DIR      (PYTHONPATH=build/python)

run() gives the cycles `vpsim run` gives for the same inputs, given as preset
names, as dicts and as files; golden()'s base plane is run()'s bit for bit;
bad input raises ValueError with vpsim's one-line message; read_sweep() reads
a sweep's table, as a DataFrame and (without pandas) as a list of dicts.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tomllib
import unittest

import numpy as np

import vpsim

VOLUME = "builtin:sphere?n=16"
ARGS = None


def command(*args):
    return subprocess.run([ARGS.vpsim, *args], check=True, capture_output=True, text=True)


def command_run(name, *args):
    """`vpsim run` into a fresh folder: its stats.json, and the folder."""
    out = os.path.join(ARGS.work, name)
    shutil.rmtree(out, ignore_errors=True)
    command("run", "--volume", VOLUME, "--out", out, *args)
    with open(os.path.join(out, "stats.json")) as f:
        return json.load(f), out


class Run(unittest.TestCase):
    def test_cycles_are_the_commands(self):
        stats, _ = command_run("run-default")
        r = vpsim.run(volume=VOLUME)
        self.assertEqual(r["stats"]["cycles"], int(stats["summary"]["cycles"]["value"]))
        self.assertEqual(r["stats"]["samples"], int(stats["summary"]["samples"]["value"]))
        self.assertEqual(r["stats"]["onchip_sram"], int(stats["summary"]["onchip_sram"]["value"]))
        for e in stats["stats"]:  # every statistic by name, as stats.json has it
            self.assertEqual(r["stats"][e["name"]], e["value"], e["name"])

    def test_dicts_and_files_are_the_commands_inputs(self):
        stats, out = command_run("run-p2", "-H", "pipelines=2", "-p", "view.azimuth=30")
        cycles = int(stats["summary"]["cycles"]["value"])
        with open(os.path.join(out, "hw.toml"), "rb") as f:
            hw = tomllib.load(f)
        with open(os.path.join(out, "scene.toml"), "rb") as f:
            scene = tomllib.load(f)
        by_dict = vpsim.run(scene=scene, hw=hw)
        by_file = vpsim.run(scene=os.path.join(out, "scene.toml"), hw=os.path.join(out, "hw.toml"))
        by_overrides = vpsim.run(volume=VOLUME, hw_overrides={"pipelines": 2}, scene_overrides=["view.azimuth=30"])
        for r in (by_dict, by_file, by_overrides):
            self.assertEqual(r["stats"]["cycles"], cycles)
        self.assertNotEqual(vpsim.run(volume=VOLUME)["stats"]["cycles"], cycles)

    def test_golden_base_plane_is_runs_bit_for_bit(self):
        r = vpsim.run(volume=VOLUME)
        g = vpsim.golden(volume=VOLUME, threads=1)
        for k in ("base_plane", "image"):
            self.assertEqual(r[k].dtype, np.float32)
            self.assertEqual(r[k].ndim, 3)
            self.assertEqual(r[k].shape[2], 4)
        self.assertTrue(np.array_equal(r["base_plane"], g["base_plane"]))
        self.assertTrue(np.array_equal(r["image"], g["image"]))
        self.assertGreater(float(g["base_plane"][..., 3].max()), 0)  # not an empty frame
        self.assertEqual(g["stats"]["samples"], vpsim.golden(volume=VOLUME, threads=2)["stats"]["samples"])

    def test_bad_input_raises_value_error_with_the_one_line_message(self):
        cases = [
            (dict(volume=VOLUME, hw_overrides=["pipelines=3"]), "pipelines: must be 1, 2, 4, 8 or 16, got 3"),
            (dict(volume=VOLUME, scene={"view": {"widht": 32}}), "did you mean"),
            (dict(volume=VOLUME, hw="no-such-preset"), "no-such-preset"),
            (dict(volume=VOLUME, hw=42), "hw: expected a dict"),
            (dict(volume=VOLUME, scene={"view": {"width": object()}}), "view.width: expected a number"),
            (dict(volume="builtin:nothing?n=16"), "nothing"),
            (dict(volume=VOLUME, hw_overrides="pipelines=2"), "hw_overrides"),
        ]
        for kwargs, text in cases:
            with self.subTest(kwargs=str(kwargs)):
                with self.assertRaises(ValueError) as e:
                    vpsim.run(**kwargs)
                self.assertIn(text, str(e.exception))
                self.assertNotIn("\n", str(e.exception))
        with self.assertRaises(ValueError):
            vpsim.golden(volume=VOLUME, scene_overrides=["view.width=-1"])


class ReadSweep(unittest.TestCase):
    def test_the_table_as_a_data_frame_and_as_rows(self):
        sweep = os.path.join(ARGS.work, "tiny.toml")
        with open(sweep, "w") as f:
            f.write(f'volume = "{VOLUME}"\n[[axis]]\nhw = "pipelines"\nvalues = [1, 2, 3]\n'
                    '[objectives]\nmaximise = ["fps"]\n')
        out = os.path.join(ARGS.work, "tiny")
        shutil.rmtree(out, ignore_errors=True)
        command("sweep", sweep, "--out", out, "--jobs", "1")
        table = vpsim.read_sweep(out)
        try:
            import pandas  # noqa: F401
            self.assertEqual(list(table["status"]), ["ok", "ok", "refused"])
            self.assertEqual(list(table["pareto"]), [False, True, False])
            self.assertEqual(list(table["cycles [cycles]"])[0], vpsim.run(volume=VOLUME, hw_overrides=["pipelines=1"])["stats"]["cycles"])
        except ImportError:
            pass
        saved = sys.modules.get("pandas")
        sys.modules["pandas"] = None  # import pandas now raises ImportError
        try:
            rows = vpsim.read_sweep(out)
        finally:
            if saved is None:
                del sys.modules["pandas"]
            else:
                sys.modules["pandas"] = saved
        self.assertIsInstance(rows, list)
        self.assertEqual([r["pipelines"] for r in rows], [1, 2, 3])
        self.assertEqual(list(rows[0])[:2], ["id", "index"])
        with self.assertRaises(ValueError):
            vpsim.read_sweep(os.path.join(ARGS.work, "no-such-sweep"))


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--vpsim", required=True)
    ap.add_argument("--work", required=True)
    ARGS, rest = ap.parse_known_args()
    os.makedirs(ARGS.work, exist_ok=True)
    unittest.main(argv=[sys.argv[0], *rest])
