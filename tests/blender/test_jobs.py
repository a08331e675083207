"""The job layer (addon/jobs.py): one options dataclass per job, whose fields are the operator's
properties and the command line's flags with the same defaults, and the command line and the
operator giving the same keys and matrices on one scene for non-default options.

The command line runs here through cli.process_file, the code a CLI run executes for each file
(its parser, options, plan and write, the save to the output file); test_cli.py runs the CLI as
a separate process.
"""

import dataclasses
import math
import tempfile
import tracemalloc
import unittest
from pathlib import Path

import bpy
import mathutils
import numpy as np
import orientkit_suite as suite

# The command line's flags that are not job options: the owners, the outputs, the run.
NOT_OPTIONS = {
    "help",
    "objects",
    "bones",
    "output",
    "output_dir",
    "in_place",
    "json",
    "json_dir",
    "launcher_json",
    "no_isolate",
}


def operator(job):
    """The operator of a job (its id is orientkit.<job>)."""
    return getattr(bpy.ops.orientkit, job)


def operator_properties(job):
    """The operator's properties by name, without rna_type."""
    props = operator(job).get_rna_type().properties
    return {prop.identifier: prop for prop in props if prop.identifier != "rna_type"}


def unit_quat(values):
    values = np.asarray(values, dtype=np.float64)
    return values / np.linalg.norm(values)


def key_quaternions(owner, frames, quats):
    """Quaternion keys as an animator sets them (keyframe_insert, Blender's default BEZIER)."""
    owner.rotation_mode = "QUATERNION"
    for frame, quat in zip(frames, quats, strict=True):
        owner.rotation_quaternion = [float(v) for v in quat]
        owner.keyframe_insert("rotation_quaternion", frame=float(frame))


def key_euler(owner, frames, angles):
    owner.rotation_mode = "XYZ"
    for frame, value in zip(frames, angles, strict=True):
        owner.rotation_euler = [float(v) for v in value]
        owner.keyframe_insert("rotation_euler", frame=float(frame))


def rotation_keys(owner):
    """Per rotation F-curve of the owner's current mode: (co (n, 2), handle_left (n, 2),
    handle_right (n, 2), interpolation identifiers)."""
    fc = suite.addon_module("fcurves")
    keys = []
    for curve in fc.find_fcurves(fc.rotation_channels(owner)):
        if curve is None:
            continue
        points = curve.keyframe_points
        arrays = []
        for name in ("co", "handle_left", "handle_right"):
            flat = np.zeros(2 * len(points), dtype=np.float32)
            points.foreach_get(name, flat)
            arrays.append(flat.reshape(-1, 2).astype(np.float64))
        keys.append((*arrays, [point.interpolation for point in points]))
    return keys


def open_file(path):
    """Open a .blend with its UI. process_file opens without (load_ui=False), which sets
    Blender's global G_FILE_NO_UI flag; an open that does not say load_ui=True keeps it, and with
    it every later wm.read_homefile keeps the undo stack (3.4), which the undo tests' fresh files
    must start without."""
    bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=True)


def select_all_objects():
    for obj in bpy.context.scene.objects:
        obj.select_set(True)
    bpy.context.view_layer.objects.active = bpy.context.scene.objects[0]


class TestOptions(unittest.TestCase):
    """For every job: the dataclass fields, the operator's properties (minus jobs.UI_ONLY) and
    the command line's flags are one set of names with one default each."""

    def setUp(self):
        self.jobs = suite.addon_module("jobs")
        self.options = suite.addon_module("options")
        self.cli = suite.addon_module("cli")
        self.parser = self.cli.build_parser()

    def fields(self, options):
        return {f.name: self.options.default(f) for f in dataclasses.fields(options)}

    def test_every_job_has_options(self):
        self.assertEqual(
            [(o.command, o.job) for o in self.jobs.OPTIONS],
            [
                ("bake", "bake_rotation"),
                ("orthonormalize", "orthonormalize"),
                ("convert", "convert_rotation_mode"),
                ("clean", "clean_quaternions"),
            ],
        )
        job = self.parser._positionals._group_actions[0]
        self.assertEqual(job.dest, "job")
        self.assertEqual(list(job.choices), [o.command for o in self.jobs.OPTIONS])

    def test_fields_are_the_operator_properties_with_their_defaults(self):
        for options in self.jobs.OPTIONS:
            with self.subTest(job=options.job):
                props = operator_properties(options.job)
                ui_only = set(self.jobs.UI_ONLY.get(options.job, {}))
                fields = self.fields(options)
                self.assertEqual(set(props) - ui_only, set(fields))
                for name, default in fields.items():
                    prop = props[name]
                    if name in ("frame_start", "frame_end"):
                        # Filled by the Range (UI_ONLY), whose default is Keys: each owner's
                        # own key range, None.
                        self.assertEqual(props["frame_range"].default, "KEYS")
                        self.assertIsNone(default)
                    elif prop.type == "FLOAT":
                        # The operator's float properties hold float32.
                        self.assertEqual(np.float32(prop.default), np.float32(default), name)
                    else:
                        self.assertEqual(prop.default, default, name)
                    option = {f.name: f for f in dataclasses.fields(options)}[name]
                    declared = self.options.declaration(option)
                    self.assertEqual(prop.name, declared.label)
                    self.assertEqual(prop.description, declared.description)
                    if prop.type == "ENUM":
                        self.assertEqual(
                            [(i.identifier, i.name, i.description) for i in prop.enum_items],
                            [tuple(item) for item in declared.choices],
                        )

    def test_flags_are_the_fields(self):
        actions = self.parser._option_string_actions
        flags = {action.dest for action in actions.values()} - NOT_OPTIONS
        every = set()
        for options in self.jobs.OPTIONS:
            for name in self.fields(options):
                every.add(name)
                self.assertIn("--" + name.replace("_", "-"), actions, name)
                if isinstance(self.fields(options)[name], bool):
                    self.assertIn("--no-" + name.replace("_", "-"), actions, name)
        self.assertEqual(flags, every)

    def test_flag_defaults_are_the_field_defaults(self):
        for options in self.jobs.OPTIONS:
            with self.subTest(job=options.job):
                args = self.parser.parse_args([options.command, "shot.blend"])
                self.assertEqual(self.cli.job_options(self.jobs, args), options())

    def test_flags_set_every_field(self):
        jobs = self.jobs
        cases = (
            (
                "bake --method squad --frame-start 2 --frame-end 9 --step 3 --tolerance 0.1 "
                "--no-keep-original --no-keep-spins --original-keys keep --timing KEYS",
                jobs.BakeOptions(
                    method="SQUAD",
                    frame_start=2,
                    frame_end=9,
                    step=3,
                    tolerance=math.radians(0.1),
                    keep_original=False,
                    keep_spins=False,
                    original_keys="KEEP",
                    timing="KEYS",
                ),
            ),
            (
                "orthonormalize --method CROSS --no-keep-scale --scale-tolerance 0.05 "
                "--no-parent-inverse --no-custom-matrices --animated",
                jobs.OrthonormalizeOptions(
                    method="CROSS",
                    keep_scale=False,
                    scale_tolerance=0.05,
                    parent_inverse=False,
                    custom_matrices=False,
                    animated=True,
                ),
            ),
            (
                "convert --mode zxy --tolerance 0.25",
                jobs.ConvertOptions(mode="ZXY", tolerance=math.radians(0.25)),
            ),
            ("clean", jobs.CleanOptions()),
        )
        for line, expected in cases:
            with self.subTest(line=line):
                job, *flags = line.split()
                args = self.parser.parse_args([job, "shot.blend", *flags])
                self.assertEqual(self.cli.job_options(jobs, args), expected)
        # Options of other jobs are accepted and unused (a farm passes the same flags to every
        # job): the bake's --step and --timing do not change an orthonormalize.
        args = self.parser.parse_args(
            ["orthonormalize", "a.blend", "--step", "4", "--timing", "KEYS"]
        )
        self.assertEqual(self.cli.job_options(jobs, args), jobs.OrthonormalizeOptions())

    def test_invalid_options_say_what_is_wrong(self):
        jobs = self.jobs
        for build, message in (
            (lambda: jobs.BakeOptions(method="BOGUS"), "unknown method 'BOGUS' (one of SLERP"),
            (lambda: jobs.BakeOptions(step=0), "step must be at least 1 frame, got 0"),
            (
                lambda: jobs.BakeOptions(frame_start=12, frame_end=3),
                "frame_end 3.0 is before frame_start 12.0",
            ),
            (
                lambda: jobs.BakeOptions(tolerance=math.radians(-1.0)),
                "tolerance must be 0 or a positive angle, got -1.0 degrees",
            ),
            (lambda: jobs.BakeOptions(timing="EASE"), "unknown timing 'EASE' (one of UNIFORM"),
            (
                lambda: jobs.BakeOptions(original_keys="SOME"),
                "unknown original_keys 'SOME' (one of AUTO, KEEP, RELEASE)",
            ),
            (
                lambda: jobs.OrthonormalizeOptions(method="POLAR"),
                "unknown method 'POLAR' (one of NEAREST, CROSS)",
            ),
            (
                lambda: jobs.OrthonormalizeOptions(scale_tolerance=-0.5),
                "scale_tolerance must be 0 or more, got -0.5",
            ),
            (lambda: jobs.ConvertOptions(mode="XYZW"), "unknown rotation mode 'XYZW'"),
        ):
            with self.subTest(message=message):
                with self.assertRaises(ValueError) as caught:
                    build()
                self.assertIn(message, str(caught.exception))


class TestOneDeclaration(unittest.TestCase):
    """An option added to a job's options dataclass is one edit: the operator's properties, the
    scene's settings and the command line's flags made from the dataclass all have it, with its
    label, description, default, bounds and choices, and each of them gives it to the job."""

    def setUp(self):
        self.jobs = suite.addon_module("jobs")
        self.options = suite.addon_module("options")
        self.props = suite.addon_module("props")
        self.operators = suite.addon_module("operators")
        option = self.options.option
        angle = self.options.ANGLE

        @dataclasses.dataclass(frozen=True)
        class Extended(self.jobs.BakeOptions):
            job = "test_extended_bake"
            command = "extended"
            sidebar, sidebar_prefix = ("smoothing", "blend"), "extended_"

            smoothing: float = option(
                0.25, "Smoothing", "How much to smooth (test)", unit=angle, min=0.0
            )
            blend: str = option(
                "SOFT",
                "Blend",
                "How to blend (test)",
                choices=(("SOFT", "Soft", "s"), ("HARD", "Hard", "h")),
            )

        self.extended = Extended
        self.registered = []

    def tearDown(self):
        if hasattr(bpy.types.Scene, "orientkit_test"):
            del bpy.types.Scene.orientkit_test
        for cls in reversed(self.registered):
            bpy.utils.unregister_class(cls)

    def register(self, cls):
        bpy.utils.register_class(cls)
        self.registered.append(cls)

    def test_the_field_is_in_the_operator_the_settings_and_the_command_line(self):
        extended = self.extended
        operator_class = type(
            "ORIENTKIT_OT_test_extended_bake",
            (self.operators._Job, bpy.types.Operator),
            {
                "bl_idname": "orientkit.test_extended_bake",
                "bl_label": "Extended Bake (test)",
                "options_class": extended,
            },
        )
        self.register(operator_class)
        props = operator_properties("test_extended_bake")
        self.assertEqual(props["smoothing"].name, "Smoothing")
        self.assertEqual(props["smoothing"].description, "How much to smooth (test)")
        self.assertEqual(props["smoothing"].subtype, "ANGLE")
        self.assertEqual(props["smoothing"].default, np.float32(0.25))
        self.assertEqual(props["smoothing"].hard_min, 0.0)
        self.assertTrue(props["smoothing"].is_skip_save)
        self.assertEqual([i.identifier for i in props["blend"].enum_items], ["SOFT", "HARD"])
        self.assertEqual(props["blend"].default, "SOFT")
        # The job's own options are all there too.
        self.assertLessEqual(set(self.fields(self.jobs.BakeOptions)), set(props))

        settings_class = type(
            "OrientkitTestSettings",
            (bpy.types.PropertyGroup,),
            {"__annotations__": self.props.settings_properties((extended,))},
        )
        self.register(settings_class)
        bpy.types.Scene.orientkit_test = bpy.props.PointerProperty(type=settings_class)
        settings = bpy.context.scene.orientkit_test
        setting = settings.bl_rna.properties["extended_smoothing"]
        self.assertEqual((setting.name, setting.subtype), ("Smoothing", "ANGLE"))
        self.assertEqual(setting.default, np.float32(0.25))
        self.assertEqual(
            set(settings.bl_rna.properties.keys()) - {"rna_type", "name"},
            {"extended_smoothing", "extended_blend"},
        )

        parser = suite.addon_module("cli").build_parser((extended,))
        args = parser.parse_args(["extended", "shot.blend", "--smoothing", "30", "--blend", "hard"])
        built = self.options.from_flags(extended, vars(args))
        self.assertEqual(built.smoothing, math.radians(30.0))  # degrees on the command line
        self.assertEqual(built.blend, "HARD")
        defaults = self.options.from_flags(
            extended, vars(parser.parse_args(["extended", "shot.blend"]))
        )
        self.assertEqual(defaults, extended())
        self.assertIn("How much to smooth (test)", parser.format_help())

        # Checked where it is built, with its bounds and choices.
        with self.assertRaises(ValueError) as caught:
            extended(smoothing=-0.1)
        self.assertIn("smoothing must be 0 or a positive angle", str(caught.exception))
        with self.assertRaises(ValueError) as caught:
            extended(blend="MIXED")
        self.assertIn("unknown blend 'MIXED' (one of SOFT, HARD)", str(caught.exception))

        # The operator gives it to the job: its options hold the property's value.
        seen = []
        original = extended.plan

        def plan(options, owners, summary=None):
            seen.append(options)
            return original(options, owners, summary)

        extended.plan = plan
        suite.fresh_file()
        try:
            owner = suite.new_object("Keyed", "QUATERNION")
            for frame in (1, 9):
                owner.keyframe_insert("rotation_quaternion", frame=frame)
            owner.select_set(True)
            result = bpy.ops.orientkit.test_extended_bake("EXEC_DEFAULT", smoothing=0.5)
            self.assertEqual(result, {"FINISHED"})
            self.assertEqual(seen[-1].smoothing, float(np.float32(0.5)))
            self.assertEqual(seen[-1].blend, "SOFT")
        finally:
            extended.plan = original
            suite.fresh_file()

    def fields(self, options):
        return {f.name for f in dataclasses.fields(options)}


class TestCommandLineIsTheOperator(unittest.TestCase):
    """One saved scene, each job run once through the command line's code (cli.process_file on
    the parsed flags) and once through the operator with the same options: the same keys and
    matrices, number for number."""

    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="orientkit-jobs-"))
        self.ok = suite.addon_module("native").load()[0]
        self.assertIsNotNone(self.ok)
        self.cli = suite.addon_module("cli")

    def tearDown(self):
        suite.fresh_file()

    def save(self, name):
        path = self.tmp / name
        bpy.ops.wm.save_as_mainfile(filepath=str(path))
        return path

    def keyed_scene(self):
        """Two quaternion objects (one with a sign flip between keys) and an Euler object with
        Blender's eased BEZIER keys, saved; returns the path."""
        suite.fresh_file()
        rng = np.random.default_rng(13)
        frames = (1, 7, 12, 20)
        quats = [unit_quat(rng.normal(size=4)) for _ in frames]
        quats[2] = -quats[2]
        key_quaternions(suite.new_object("Quat"), frames, quats)
        key_quaternions(
            suite.new_object("Other"), (3, 9, 16), [unit_quat(rng.normal(size=4)) for _ in range(3)]
        )
        key_euler(suite.new_object("Euler"), (1, 10, 18), rng.uniform(-2.0, 2.0, size=(3, 3)))
        return self.save("keyed.blend")

    def via_cli(self, path, command, flags):
        """Run the command line's job on `path`; the output file opened."""
        target = self.tmp / f"{path.stem}.cli.blend"
        args = self.cli.build_parser().parse_args([command, str(path), *flags])
        record = self.cli.process_file(bpy, args, str(path), str(target))
        self.assertTrue(record["ok"], record)
        open_file(target)
        return record["summary"]

    def via_operator(self, path, job, props):
        open_file(path)
        select_all_objects()
        result = operator(job)("EXEC_DEFAULT", **props)
        self.assertEqual(result, {"FINISHED"})

    def keys_by_owner(self):
        return {obj.name: rotation_keys(obj) for obj in bpy.context.scene.objects}

    def assert_same_keys(self, cli_keys, operator_keys):
        self.assertEqual(sorted(cli_keys), sorted(operator_keys))
        for name, curves in cli_keys.items():
            other = operator_keys[name]
            self.assertEqual(len(curves), len(other), name)
            for (co, left, right, modes), (co2, left2, right2, modes2) in zip(
                curves, other, strict=True
            ):
                self.assertEqual(modes, modes2, name)
                np.testing.assert_array_equal(co, co2, err_msg=name)
                np.testing.assert_array_equal(left, left2, err_msg=name)
                np.testing.assert_array_equal(right, right2, err_msg=name)

    def test_bake_timing_keys_squad_tolerance(self):
        path = self.keyed_scene()
        flags = ["--method", "SQUAD", "--timing", "KEYS", "--tolerance", "0.1"]
        summary = self.via_cli(path, "bake", flags)
        cli_keys = self.keys_by_owner()
        props = {"method": "SQUAD", "timing": "KEYS", "tolerance": math.radians(0.1)}
        self.via_operator(path, "bake_rotation", props)
        operator_keys = self.keys_by_owner()
        self.assert_same_keys(cli_keys, operator_keys)
        # A bake with a tolerance writes BEZIER keys, within 0.1 degree of the motion.
        self.assertEqual(summary["owners"], ["Euler", "Other", "Quat"])
        self.assertLessEqual(summary["max_error_deg"], 0.1)
        self.assertGreater(summary["keys_written"], 0)
        modes = {m for curves in cli_keys.values() for *_, ms in curves for m in ms}
        self.assertEqual(modes, {"BEZIER"})

    def test_bake_linear_custom_range(self):
        path = self.keyed_scene()
        flags = ["--tolerance", "0", "--step", "2", "--frame-start", "3", "--frame-end", "15"]
        flags += ["--no-keep-spins", "--no-keep-original"]
        self.via_cli(path, "bake", flags)
        cli_keys = self.keys_by_owner()
        props = {"tolerance": 0.0, "step": 2, "frame_range": "CUSTOM", "frame_start": 3}
        props.update(frame_end=15, keep_spins=False, keep_original=False)
        self.via_operator(path, "bake_rotation", props)
        self.assert_same_keys(cli_keys, self.keys_by_owner())
        # Tolerance 0: LINEAR keys every 2 frames from 3 to 15 and at every key frame inside,
        # the original keys outside the range kept.
        quat = cli_keys["Quat"][0]
        frames = quat[0][:, 0]
        inside = frames[(frames >= 3) & (frames <= 15)]
        np.testing.assert_array_equal(inside, [3, 5, 7, 9, 11, 12, 13, 15])
        np.testing.assert_array_equal(frames[(frames < 3) | (frames > 15)], [1, 20])

    def test_orthonormalize_without_scale_and_animated(self):
        suite.fresh_file()
        drift = np.array([[1.0, 0.05, 0.0], [0.02, 1.0, -0.03], [0.0, 0.04, 1.0]])
        parent = suite.new_object("Parent")
        child = suite.new_object("Child", "QUATERNION")
        child.parent = parent
        inverse = np.eye(4)
        inverse[:3, :3] = drift * 1.5
        inverse[:3, 3] = (1.0, 2.0, 3.0)
        child.matrix_parent_inverse = mathutils.Matrix(inverse.tolist())
        child["aim"] = mathutils.Matrix((drift * 2.0).tolist())
        child.scale = (1.004, 2.0, 0.5)
        key_quaternions(child, (1, 10), [(2.0, 0.4, 0.0, 0.2), (0.5, 0.5, -0.5, 0.1)])
        child.rotation_quaternion = (1.2, 0.1, 0.3, 0.0)  # unkeyed drift of the current pose
        path = self.save("drifted.blend")
        summary = self.via_cli(path, "orthonormalize", ["--no-keep-scale", "--animated"])
        matrices = self.matrices()
        cli_keys = self.keys_by_owner()
        self.via_operator(path, "orthonormalize", {"keep_scale": False, "animated": True})
        self.assertEqual(matrices, self.matrices())
        self.assert_same_keys(cli_keys, self.keys_by_owner())
        self.assertEqual(summary["owners"], ["Child"])  # Parent is a rotation already
        self.assertLess(summary["error_after"], 1e-6)
        basis, parent_inverse, aim = (np.array(m) for m in matrices["Child"])
        # keep_scale off: every axis of the transform has length 1; the parent inverse and the
        # matrix property keep their intended scale (about 1.5 and 2: the drift is under 0.3
        # percent of it), their axes rebuilt square.
        np.testing.assert_allclose(np.linalg.norm(basis[:3, :3], axis=0), 1.0, atol=1e-6)
        for matrix, scale in ((parent_inverse[:3, :3], 1.5), (aim, 2.0)):
            gram = matrix.T @ matrix
            np.testing.assert_allclose(gram - np.diag(np.diag(gram)), 0.0, atol=1e-6)
            np.testing.assert_allclose(np.sqrt(np.diag(gram)), scale, rtol=3e-3)
        np.testing.assert_allclose(parent_inverse[:3, 3], [1.0, 2.0, 3.0], atol=1e-6)
        # animated: the quaternion keys normalized.
        co = np.array([curve[0][:, 1] for curve in cli_keys["Child"]]).T
        np.testing.assert_allclose(np.linalg.norm(co, axis=1), 1.0, atol=1e-6)
        np.testing.assert_allclose(co[0], unit_quat([2.0, 0.4, 0.0, 0.2]), atol=1e-6)

    def matrices(self):
        """matrix_basis, matrix_parent_inverse and the 'aim' property of every object, as
        nested lists of floats."""
        matrix_property = suite.addon_module("repair").matrix_property
        found = {}
        for obj in bpy.context.scene.objects:
            aim = obj.get("aim")
            aim = None if aim is None else matrix_property(aim).tolist()
            found[obj.name] = (
                np.array(obj.matrix_basis).tolist(),
                np.array(obj.matrix_parent_inverse).tolist(),
                aim,
            )
        return found

    def test_convert_with_tolerance(self):
        path = self.keyed_scene()
        summary = self.via_cli(path, "convert", ["--mode", "ZXY", "--tolerance", "0.1"])
        cli_keys = self.keys_by_owner()
        modes = {obj.name: obj.rotation_mode for obj in bpy.context.scene.objects}
        self.via_operator(
            path, "convert_rotation_mode", {"mode": "ZXY", "tolerance": math.radians(0.1)}
        )
        self.assert_same_keys(cli_keys, self.keys_by_owner())
        self.assertEqual(modes, {"Quat": "ZXY", "Other": "ZXY", "Euler": "ZXY"})
        self.assertLessEqual(summary["max_error_deg"], 0.1)


class TestSummaryCounts(unittest.TestCase):
    """Summary.mark_done counts each owner once, in the order first marked, by kind, however
    often a job marks it and whatever `done` held before."""

    def tearDown(self):
        suite.fresh_file()

    def test_each_owner_once(self):
        suite.fresh_file()
        a, b = suite.new_object("A"), suite.new_object("B")
        rig = suite.new_armature("Rig", ["root", "arm"])
        root, arm = rig.pose.bones
        summary_module = suite.addon_module("summary")
        summary = summary_module.Summary("keys")
        for owner in (a, root, a, b, arm, root, rig.pose.bones["arm"]):
            summary.mark_done(owner)
        self.assertEqual(summary.done, ["A", "Rig: root", "B", "Rig: arm"])
        self.assertEqual(summary.kinds, {"object": 2, "bone": 2})
        given = summary_module.Summary("keys", done=["B"], kinds={"object": 1})
        for owner in (a, b, a):
            given.mark_done(owner)
        self.assertEqual(given.done, ["B", "A"])
        self.assertEqual(given.kinds, {"object": 2})


class TestOnePass(unittest.TestCase):
    """Owners of several rotation modes (objects and the pose bones of one armature) planned in
    one pass: each owner's keys are exactly those of a bake of that owner alone, and each ID
    gets one new action."""

    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="orientkit-jobs-"))

    def tearDown(self):
        suite.fresh_file()

    def scene(self):
        suite.fresh_file()
        rng = np.random.default_rng(7)
        frames = (1, 6, 14, 21)
        for name, mode in (("A", "QUATERNION"), ("B", "XYZ"), ("C", "ZXY"), ("D", "QUATERNION")):
            obj = suite.new_object(name)
            if mode == "QUATERNION":
                key_quaternions(obj, frames, [unit_quat(rng.normal(size=4)) for _ in frames])
            else:
                key_euler(obj, frames, rng.uniform(-2.0, 2.0, size=(4, 3)))
                obj.rotation_mode = mode
        axis = suite.new_object("E", "AXIS_ANGLE")
        for frame in frames:
            axis.rotation_axis_angle = [rng.uniform(0.1, 3.0), *unit_quat(rng.normal(size=3))]
            axis.keyframe_insert("rotation_axis_angle", frame=float(frame))
        rig = suite.new_armature("Rig", ["root", "arm"])
        for bone, mode in zip(rig.pose.bones, ("QUATERNION", "YXZ"), strict=True):
            bone.rotation_mode = mode
            for frame in frames:
                if mode == "QUATERNION":
                    bone.rotation_quaternion = unit_quat(rng.normal(size=4)).tolist()
                    bone.keyframe_insert("rotation_quaternion", frame=float(frame))
                else:
                    bone.rotation_euler = rng.uniform(-2.0, 2.0, size=3).tolist()
                    bone.keyframe_insert("rotation_euler", frame=float(frame))
        path = self.tmp / "modes.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(path))
        return path

    def bake(self, path, names):
        """Bake the objects `names` (the rig: its keyed bones) in a fresh open of `path`;
        returns the keys of every owner baked, by label."""
        open_file(path)
        for obj in bpy.context.scene.objects:
            obj.select_set(obj.name in names)
        bpy.context.view_layer.objects.active = bpy.data.objects[names[0]]
        props = {"method": "SQUAD", "tolerance": math.radians(0.1)}
        self.assertEqual(operator("bake_rotation")("EXEC_DEFAULT", **props), {"FINISHED"})
        keys = {}
        for name in names:
            obj = bpy.data.objects[name]
            if obj.type == "ARMATURE":
                for bone in obj.pose.bones:
                    keys[f"{name}: {bone.name}"] = rotation_keys(bone)
            else:
                keys[name] = rotation_keys(obj)
        return keys

    def test_each_owner_as_if_baked_alone(self):
        path = self.scene()
        names = ["A", "B", "C", "D", "E", "Rig"]
        together = self.bake(path, names)
        # One new action per ID (the rig's two bones share one), the originals kept.
        self.assertEqual(len(bpy.data.actions), 2 * len(names))
        for name in names:
            action = bpy.data.objects[name].animation_data.action
            self.assertTrue(action.name.endswith(" (orientkit)"), action.name)
        alone = {}
        for name in names:
            alone.update(self.bake(path, [name]))
        self.assertEqual(sorted(together), sorted(alone))
        for label, curves in together.items():
            self.assertEqual(len(curves), len(alone[label]), label)
            self.assertGreater(len(curves[0][0]), 0, label)
            for (co, left, right, modes), (co2, left2, right2, modes2) in zip(
                curves, alone[label], strict=True
            ):
                self.assertEqual(modes, modes2, label)
                np.testing.assert_array_equal(co, co2, err_msg=label)
                np.testing.assert_array_equal(left, left2, err_msg=label)
                np.testing.assert_array_equal(right, right2, err_msg=label)

    def test_the_failing_owner_is_named(self):
        # The native pass bakes the owners together; its error names the owner of the bad key
        # (the middle one of three), and nothing is written.
        suite.fresh_file()
        for name, middle in (
            ("A", (0.5, 0.5, 0.5, 0.5)),
            ("Zero", (0, 0, 0, 0)),
            ("C", (0, 1, 0, 0)),
        ):
            key_quaternions(
                suite.new_object(name), (1, 5, 10), [(1, 0, 0, 0), middle, (1, 0, 0, 0)]
            )
        select_all_objects()
        actions = len(bpy.data.actions)
        with self.assertRaisesRegex(RuntimeError, r"Zero: .*zero quaternion.*nothing was changed"):
            operator("bake_rotation")("EXEC_DEFAULT", tolerance=0.0)
        self.assertEqual(len(bpy.data.actions), actions)


class TestBatches(unittest.TestCase):
    """The owners of one representation are baked in batches of about bake_groups.BATCH_SAMPLES
    samples: each owner's keys are those of a bake of that owner alone, an error names its owner
    in whichever batch it is, and the bake's Python allocations (tracemalloc: numpy buffers and
    Python objects) stay within twice the bytes of the keys it writes (8 a key: the float32
    frame and value of foreach_set's buffer) in a dense bake."""

    OWNERS = 8
    LAST_FRAME = 3001  # 3001 samples an owner, 12001 with a tolerance: several batches

    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="orientkit-batches-"))
        suite.fresh_file()
        rng = np.random.default_rng(11)
        frames = np.arange(1.0, self.LAST_FRAME + 1.0, 100.0)
        for i in range(self.OWNERS):
            quats = [unit_quat(rng.normal(size=4)) for _ in frames]
            key_quaternions(suite.new_object(f"O{i}"), frames, quats)
        self.path = self.tmp / "batches.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(self.path))
        self.jobs = suite.addon_module("jobs")
        self.assertGreater(
            self.OWNERS * self.LAST_FRAME, 2 * suite.addon_module("bake_groups").BATCH_SAMPLES
        )

    def tearDown(self):
        suite.fresh_file()

    def bake(self, names, tolerance):
        """The keys of the objects `names` baked together in a fresh open of the file."""
        open_file(self.path)
        owners = [bpy.data.objects[name] for name in names]
        self.jobs.BakeOptions(method="SLERP", tolerance=tolerance).plan(owners).write()
        return {name: rotation_keys(bpy.data.objects[name]) for name in names}

    def test_each_owner_as_if_baked_alone(self):
        names = [f"O{i}" for i in range(self.OWNERS)]
        for tolerance in (0.0, math.radians(0.1)):
            together = self.bake(names, tolerance)
            for name in names:
                alone = self.bake([name], tolerance)[name]
                self.assertEqual(len(together[name]), 4, name)
                for (co, left, right, modes), (co2, left2, right2, modes2) in zip(
                    together[name], alone, strict=True
                ):
                    self.assertEqual(modes, modes2, name)
                    np.testing.assert_array_equal(co, co2, err_msg=name)
                    np.testing.assert_array_equal(left, left2, err_msg=name)
                    np.testing.assert_array_equal(right, right2, err_msg=name)

    def test_the_failing_owner_of_a_later_batch_is_named(self):
        open_file(self.path)
        last = bpy.data.objects[f"O{self.OWNERS - 1}"]
        last.rotation_quaternion = (0.0, 0.0, 0.0, 0.0)
        last.keyframe_insert("rotation_quaternion", frame=1.0)
        owners = [bpy.data.objects[f"O{i}"] for i in range(self.OWNERS)]
        with self.assertRaisesRegex(ValueError, rf"^{last.name}: .*zero quaternion"):
            self.jobs.BakeOptions(method="SLERP", tolerance=0.0).plan(owners)

    def test_python_memory_within_twice_the_keys(self):
        # The dense bake (tolerance 0: a key at every sample); a fitted one writes far fewer keys
        # than it samples, and holds one batch's samples at a time.
        open_file(self.path)
        owners = [bpy.data.objects[f"O{i}"] for i in range(self.OWNERS)]
        plan = self.jobs.BakeOptions(method="SLERP", tolerance=0.0)
        tracemalloc.start()
        try:
            summary = plan.plan(owners).write()
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        self.assertEqual(summary.keys_written, 4 * self.OWNERS * self.LAST_FRAME)
        self.assertLessEqual(peak, 2 * 8 * summary.keys_written)


if __name__ == "__main__":
    unittest.main()
