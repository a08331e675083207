// orientkit's batch CLI as a Flamenco job type: one task per .blend file, each running Blender
// on the installed add-on's cli.py for that file. Put this file in the `scripts` folder beside
// flamenco-manager (the job type is then "orientkit-batch").
//
// Each task is one `exec` command (the Worker runs the executable directly; the task fails when
// its exit status is not 0):
//   {blender} -b --factory-startup --python-exit-code 1 --python <cli_script> --
//     <operation> <file> --output-dir <output_dir> --json <output_dir>/<name>.orientkit.json
//     --no-isolate <the operation's options>
// writing <output_dir>/<name>.orientkit.blend and its result <name>.orientkit.json (the CLI's
// summary of that one file). The input is never written; a task run again writes the same
// output (the CLI saves through a temporary file renamed over it and removes the result first).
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
        { key: "cli_script", type: "string", subtype: "file_path", required: true,
          description: "cli.py of the installed add-on (<scripts>/addons/orientkit/cli.py)" },
        { key: "blender", type: "string", default: "{blender}", visible: "web",
          description: "The Blender that runs the CLI (default: the Manager's blender variable)" },
        { key: "operation", type: "string", default: "bake",
          choices: ["bake", "orthonormalize", "convert", "clean"] },
        { key: "objects", type: "string", default: "",
          description: "Comma-separated object names; empty for every object" },
        { key: "bones", type: "string", default: "all",
          description: "all, or comma-separated pose bone names" },
        { key: "method", type: "string", default: "",
          description: "bake: SLERP, SQUAD, NLERP, EULER, AXIS_ANGLE, EXPMAP; orthonormalize: NEAREST, CROSS; empty for the default" },
        { key: "tolerance", type: "string", default: "",
          description: "bake/convert, degrees; empty for the operation's default" },
        { key: "step", type: "int32", default: 1, propargs: { min: 1 },
          description: "bake: frames between the LINEAR keys of tolerance 0" },
        { key: "frame_start", type: "string", default: "",
          description: "bake: first frame; empty for the keyed range" },
        { key: "frame_end", type: "string", default: "",
          description: "bake: last frame; empty for the keyed range" },
        { key: "original_keys", type: "string", default: "AUTO", choices: ["AUTO", "KEEP", "RELEASE"] },
        { key: "timing", type: "string", default: "UNIFORM", choices: ["UNIFORM", "KEYS"] },
        { key: "keep_original", type: "bool", default: true,
          description: "bake: into a new action, the original kept (off: replace the keys)" },
        { key: "keep_spins", type: "bool", default: true },
        { key: "mode", type: "string", default: "QUATERNION",
          description: "convert: the target rotation mode" },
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

// The CLI's options after the file, from the settings (an empty string leaves an option out).
function cliOptions(settings) {
    const options = [
        "--bones", setting(settings, "bones"),
        "--step", String(setting(settings, "step")),
        "--original-keys", setting(settings, "original_keys"),
        "--timing", setting(settings, "timing"),
        "--mode", setting(settings, "mode"),
    ];
    const optional = {
        objects: "--objects", method: "--method", tolerance: "--tolerance",
        frame_start: "--frame-start", frame_end: "--frame-end",
    };
    for (const key of Object.keys(optional)) {
        const value = String(setting(settings, key)).trim();
        if (value !== "") {
            options.push(optional[key], value);
        }
    }
    if (!setting(settings, "keep_original")) {
        options.push("--no-keep-original");
    }
    if (!setting(settings, "keep_spins")) {
        options.push("--no-keep-spins");
    }
    return options;
}

function compileJob(job) {
    const settings = job.settings;
    const operation = setting(settings, "operation");
    const outputDir = setting(settings, "output_dir");
    const options = cliOptions(settings);
    for (const file of inputFiles(settings)) {
        const stem = path.stem(file);
        const task = author.Task(`${operation} ${stem}`, "blender");
        task.addCommand(author.Command("exec", {
            exe: setting(settings, "blender"),
            args: [
                "-b", "--factory-startup", "--python-exit-code", "1",
                "--python", setting(settings, "cli_script"), "--",
                operation, file,
                "--output-dir", outputDir,
                "--json", path.join(outputDir, `${stem}.orientkit.json`),
                "--no-isolate",
            ].concat(options),
        }));
        job.addTask(task);
    }
}
