// orientkit's batch CLI as a Flamenco job type: one task per chunk of `chunk_size` .blend files
// (like the frame chunks of Flamenco's own render job type), each running one Blender over its
// files. Put this file in the `scripts` folder beside flamenco-manager (the job type is then
// "orientkit-batch").
//
// Each task is one `exec` command (the Worker runs the executable directly; the task fails when
// its exit status is not 0). `launcher` chooses the command:
//   extension (Blender 4.2+, the add-on installed as an extension and enabled):
//     {blender} -c orientkit <operation> <files...> --output-dir <output_dir>
//       --json-dir <output_dir> --no-isolate <the operation's options>
//   script (Blender 3.x-4.1, the legacy add-on):
//     {blender} -b --factory-startup --python-exit-code 1 --python <cli_script> -- <the same>
// writing, per file, <output_dir>/<name>.orientkit.blend and its result <name>.orientkit.json
// (the CLI's summary of that one file, written as soon as the file is done). The input is never
// written; a task run again writes the same outputs (the CLI saves through a temporary file
// renamed over each output and removes its files' results first).
//
// Exit status (the CLI's contract, docs/farm.md): 0 done; 2 bad options, 3 bad input: the same
// task fails again; anything else: failed, a retry may succeed. Flamenco retries every failed
// task on other Workers alike; the status in the task log says which failure it was.
//
// Files: `files` lists the .blend files separated by ";". Submitted from Blender, its eval lists
// the .blend files beside the open file (leaving out earlier outputs). Two files with one name
// would write one output: the job is refused before any task runs.

const JOB_TYPE = {
    label: "orientkit batch",
    description: "Bake, orthonormalize, convert or clean rotations in many .blend files",
    settings: [
        { key: "files", type: "string", required: true,
          eval: "';'.join(sorted(str(p) for p in Path(abspath(bpy.data.filepath)).parent.glob('*.blend') if not p.name.endswith('.orientkit.blend')))",
          evalInfo: { showLinkButton: true, description: "The .blend files beside this one" },
          description: "The .blend files, separated by ';'" },
        { key: "output_dir", type: "string", subtype: "dir_path", required: true,
          description: "Folder of the outputs and their results (created if missing)" },
        { key: "launcher", type: "string", default: "extension", choices: ["extension", "script"],
          description: "extension: `blender -c orientkit`, Blender 4.2+ with the extension installed and enabled; script: Blender 3.x-4.1 running the legacy add-on's cli_script" },
        { key: "cli_script", type: "string", subtype: "file_path", default: "",
          description: "script launcher only: cli.py of the installed legacy add-on (<scripts>/addons/orientkit/cli.py)" },
        { key: "chunk_size", type: "int32", default: 1, visible: "submission",
          description: "Files per task, run in one Blender process (one start for all of them)" },
        { key: "blender", type: "string", default: "{blender}", visible: "web",
          description: "The Blender that runs the CLI (default: the Manager's blender variable)" },
        { key: "operation", type: "string", default: "bake",
          choices: ["bake", "orthonormalize", "convert", "clean"] },
        { key: "objects", type: "string", default: "",
          description: "Comma-separated object names; empty for every object" },
        { key: "bones", type: "string", default: "all",
          description: "all, or comma-separated pose bone names" },
        // The operations' options, one setting each (tests/farm checks them against the
        // add-on's declarations, addon/jobs.py): empty (or a boolean's default) for the
        // operation's default, which the CLI holds.
        { key: "method", type: "string", default: "",
          description: "bake: SLERP, SQUAD, NLERP, EULER, AXIS_ANGLE, EXPMAP; orthonormalize: NEAREST, CROSS; empty for the default" },
        { key: "tolerance", type: "string", default: "",
          description: "bake/convert, degrees; empty for the operation's default" },
        { key: "step", type: "string", default: "",
          description: "bake: frames between the LINEAR keys of tolerance 0; empty for the default" },
        { key: "frame_start", type: "string", default: "",
          description: "bake: first frame; empty for the keyed range" },
        { key: "frame_end", type: "string", default: "",
          description: "bake: last frame; empty for the keyed range" },
        { key: "original_keys", type: "string", default: "",
          description: "bake: AUTO, KEEP, RELEASE; empty for the default" },
        { key: "timing", type: "string", default: "",
          description: "bake: UNIFORM, KEYS; empty for the default" },
        { key: "keep_original", type: "bool", default: true,
          description: "bake: into a new action, the original kept (off: replace the keys)" },
        { key: "keep_spins", type: "bool", default: true,
          description: "bake: keep keyed turns of more than half a turn" },
        { key: "mode", type: "string", default: "",
          description: "convert: the target rotation mode (QUATERNION, AXIS_ANGLE, XYZ, XZY, YXZ, YZX, ZXY, ZYX); empty for the default" },
        { key: "keep_scale", type: "bool", default: true,
          description: "orthonormalize: keep the intended scale (off: every axis length 1)" },
        { key: "scale_tolerance", type: "string", default: "",
          description: "orthonormalize: axis lengths within this of 1 are drift; empty for the default" },
        { key: "parent_inverse", type: "bool", default: true,
          description: "orthonormalize: also repair the parent inverse matrices" },
        { key: "custom_matrices", type: "bool", default: true,
          description: "orthonormalize: also repair matrix custom properties" },
        { key: "animated", type: "bool", default: false,
          description: "orthonormalize: also normalize the quaternion keys" },
    ]
};

// A setting as submitted, or its JOB_TYPE default when the submission leaves it out.
function setting(settings, key) {
    if (settings[key] !== undefined && settings[key] !== null) {
        return settings[key];
    }
    for (const s of JOB_TYPE.settings) {
        if (s.key === key) {
            if (s.required) {
                throw `setting "${key}" is required`;
            }
            return s.default;
        }
    }
    throw `unknown setting "${key}"`;
}

// The .blend files of the `files` setting, each once; throws when two share a name (they would
// write one output).
function inputFiles(settings) {
    const files = String(setting(settings, "files")).split(";")
        .map((f) => f.trim()).filter((f) => f !== "");
    if (files.length === 0) {
        throw "no .blend files in the files setting";
    }
    const byName = {};
    for (const file of files) {
        const stem = path.stem(file);
        if (byName[stem] !== undefined) {
            throw `${byName[stem]} and ${file} would write one output ${stem}.orientkit.blend`;
        }
        byName[stem] = file;
    }
    return files;
}

// The CLI's options after the file, from the settings: a string setting left empty leaves its
// flag out (the operation's default), a boolean gives its flag where it is not its default.
const STRING_FLAGS = {
    objects: "--objects", method: "--method", tolerance: "--tolerance", step: "--step",
    frame_start: "--frame-start", frame_end: "--frame-end", original_keys: "--original-keys",
    timing: "--timing", mode: "--mode", scale_tolerance: "--scale-tolerance",
};
const BOOL_FLAGS = {
    keep_original: "--no-keep-original", keep_spins: "--no-keep-spins",
    keep_scale: "--no-keep-scale", parent_inverse: "--no-parent-inverse",
    custom_matrices: "--no-custom-matrices", animated: "--animated",
};

function cliOptions(settings) {
    const options = ["--bones", setting(settings, "bones")];
    for (const key of Object.keys(STRING_FLAGS)) {
        const value = String(setting(settings, key)).trim();
        if (value !== "") {
            options.push(STRING_FLAGS[key], value);
        }
    }
    for (const key of Object.keys(BOOL_FLAGS)) {
        const fallback = JOB_TYPE.settings.find((s) => s.key === key).default;
        if (Boolean(setting(settings, key)) !== fallback) {
            options.push(BOOL_FLAGS[key]);
        }
    }
    return options;
}

// The command line that starts the CLI, before its job and files.
function launcherArgs(settings) {
    const launcher = setting(settings, "launcher");
    if (launcher === "extension") {
        return ["-c", "orientkit"];
    }
    if (launcher !== "script") {
        throw `setting "launcher" is "${launcher}": extension or script`;
    }
    const script = String(setting(settings, "cli_script")).trim();
    if (script === "") {
        throw 'setting "cli_script" is required by the script launcher';
    }
    return ["-b", "--factory-startup", "--python-exit-code", "1", "--python", script, "--"];
}

function chunkSize(settings) {
    const size = Number(setting(settings, "chunk_size"));
    if (!Number.isInteger(size) || size < 1) {
        throw `setting "chunk_size" is ${setting(settings, "chunk_size")}: a whole number, 1 or more`;
    }
    return size;
}

function compileJob(job) {
    const settings = job.settings;
    const operation = setting(settings, "operation");
    const outputDir = setting(settings, "output_dir");
    const launcher = launcherArgs(settings);
    const size = chunkSize(settings);
    const options = cliOptions(settings);
    const files = inputFiles(settings);
    for (let start = 0; start < files.length; start += size) {
        const chunk = files.slice(start, start + size);
        const first = path.stem(chunk[0]);
        const last = path.stem(chunk[chunk.length - 1]);
        const name = chunk.length === 1 ? `${operation} ${first}` : `${operation} ${first}..${last}`;
        const task = author.Task(name, "blender");
        task.addCommand(author.Command("exec", {
            exe: setting(settings, "blender"),
            args: launcher.concat([operation], chunk, [
                "--output-dir", outputDir, "--json-dir", outputDir, "--no-isolate",
            ], options),
        }));
        job.addTask(task);
    }
}
