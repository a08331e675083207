# orientkit's batch CLI on a render farm: tasks of ChunkSize files each, then one summary.
#
#   openjd check farm/openjd/orientkit-batch.yaml
#   openjd run farm/openjd/orientkit-batch.yaml --step Summary --run-dependencies \
#     -p '{"Files": ["/shots/010.blend", "/shots/020.blend"], "OutputDir": "/shots/baked"}'
#
# Launcher: `extension` (Blender 4.2+, the add-on installed as an extension and enabled in the
# worker's preferences) runs `blender -c orientkit ...`; `script` (Blender 3.x-4.1, the legacy
# add-on) runs `blender -b --factory-startup --python <CliScript> -- ...`.
#
# Step Process: a task per chunk of ChunkSize files of Files (OpenJD's TASK_CHUNKING: the task
# parameter is a range of indices into Files). Each runs one Blender over its files with
# --no-isolate (the task is the files' own Blender process) and writes, per file,
# OutputDir/<name>.orientkit.blend and its result OutputDir/<name>.orientkit.json (the CLI's
# --json-dir: the summary of that one file, written as soon as the file is done). The input is
# never written. A retried task writes the same outputs again: the CLI saves through a temporary
# file renamed over each output and removes its files' results before it starts.
#
# Exit status of a task (the CLI's, documented in its docstring and docs/farm.md):
#   0 done; 2 bad options and 3 bad input: do not retry, the same task fails again;
#   anything else (1, a crashed Blender): failed, a retry may succeed.
#
# Step Summary: after every task succeeded, gathers the results into
# OutputDir/orientkit-summary.json (the CLI's summary format, one record per file in the
# order of Files) and exits with the same contract; two inputs with one file name would write
# one output, which it reports as bad input.
#
# Files lists the .blend files; a template cannot list a folder (its tasks are fixed when the
# job is created), so a submitter lists the folder: docs/farm.md.
specificationVersion: jobtemplate-2023-09
extensions: [EXPR, TASK_CHUNKING]
name: "orientkit {{Param.Operation}}"
description: orientkit's batch CLI over .blend files, ChunkSize files per task.
parameterDefinitions:
  - name: Files
    type: LIST[PATH]
    objectType: FILE
    dataFlow: IN
    minLength: 1
    description: The .blend files (file names unique within the job).
  - name: OutputDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
    description: Folder of the outputs, the results and the summary (created if missing).
  - name: Launcher
    type: STRING
    allowedValues: [extension, script]
    default: extension
    description: "extension: `blender -c orientkit`, Blender 4.2+ with the extension installed
      and enabled; script: Blender 3.x-4.1 running the legacy add-on's CliScript."
  - name: CliScript
    type: PATH
    objectType: FILE
    dataFlow: IN
    default: ""
    description: "script launcher only: cli.py of the installed legacy add-on
      (<scripts>/addons/orientkit/cli.py)."
  - name: ChunkSize
    type: INT
    minValue: 1
    default: 1
    description: Files per task, run in one Blender process (one start for all of them).
  - name: BlenderExecutable
    type: STRING
    default: blender
    description: The Blender that runs the CLI (a name on PATH or a path).
  - name: Operation
    type: STRING
    allowedValues: [bake, orthonormalize, convert, clean]
    default: bake
  - name: Objects
    type: STRING
    default: ""
    description: Comma-separated object names; empty for every object.
  - name: Bones
    type: STRING
    default: all
    description: all, or comma-separated pose bone names.
  # The operations' options, one parameter each (tests/farm checks them against the add-on's
  # declarations, addon/jobs.py): empty (or a boolean's default) for the operation's default,
  # which the CLI holds; an option of another operation is accepted and unused.
  - name: Method
    type: STRING
    default: ""
    description: "bake: SLERP, SQUAD, NLERP, EULER, AXIS_ANGLE, EXPMAP; orthonormalize: NEAREST,
      CROSS; empty for the operation's default."
  - name: Tolerance
    type: STRING
    default: ""
    description: bake/convert, degrees; empty for the operation's default.
  - name: Step
    type: STRING
    default: ""
    description: "bake: frames between the LINEAR keys of tolerance 0; empty for the default."
  - name: FrameStart
    type: STRING
    default: ""
    description: "bake: first frame; empty for the keyed range."
  - name: FrameEnd
    type: STRING
    default: ""
    description: "bake: last frame; empty for the keyed range."
  - name: OriginalKeys
    type: STRING
    default: ""
    description: "bake: AUTO, KEEP, RELEASE; empty for the default."
  - name: Timing
    type: STRING
    default: ""
    description: "bake: UNIFORM, KEYS; empty for the default."
  - name: KeepOriginal
    type: BOOL
    default: true
    description: "bake: into a new action, the original kept (false: replace the keys)."
  - name: KeepSpins
    type: BOOL
    default: true
    description: "bake: keep keyed turns of more than half a turn."
  - name: Mode
    type: STRING
    default: ""
    description: "convert: the target rotation mode (QUATERNION, AXIS_ANGLE, XYZ, XZY, YXZ,
      YZX, ZXY, ZYX); empty for the default."
  - name: KeepScale
    type: BOOL
    default: true
    description: "orthonormalize: keep the intended scale (false: every axis length 1)."
  - name: ScaleTolerance
    type: STRING
    default: ""
    description: "orthonormalize: axis lengths within this of 1 are drift; empty for the default."
  - name: ParentInverse
    type: BOOL
    default: true
    description: "orthonormalize: also repair the parent inverse matrices."
  - name: CustomMatrices
    type: BOOL
    default: true
    description: "orthonormalize: also repair matrix custom properties."
  - name: Animated
    type: BOOL
    default: false
    description: "orthonormalize: also normalize the quaternion keys."
steps:
  - name: Process
    parameterSpace:
      taskParameterDefinitions:
        - name: Index
          type: CHUNK[INT]
          range: "{{ range(len(RawParam.Files)) }}"
          chunks:
            defaultTaskCount: "{{Param.ChunkSize}}"
            rangeConstraint: CONTIGUOUS
    script:
      actions:
        onRun:
          command: "{{Param.BlenderExecutable}}"
          args:
            - "{{ ['-c', 'orientkit'] if Param.Launcher == 'extension' else ['-b',
              '--factory-startup', '--python-exit-code', '1', '--python', Param.CliScript, '--'] }}"
            - "{{Param.Operation}}"
            - "{{ [Param.Files[i] for i in range_expr(Task.Param.Index)] }}"
            - --output-dir
            - "{{Param.OutputDir}}"
            - --json-dir
            - "{{Param.OutputDir}}"
            - --no-isolate
            - --bones
            - "{{Param.Bones}}"
            - "{{ ['--objects', Param.Objects] if Param.Objects != '' else null }}"
            - "{{ ['--method', Param.Method] if Param.Method != '' else null }}"
            - "{{ ['--tolerance', Param.Tolerance] if Param.Tolerance != '' else null }}"
            - "{{ ['--step', Param.Step] if Param.Step != '' else null }}"
            - "{{ ['--frame-start', Param.FrameStart] if Param.FrameStart != '' else null }}"
            - "{{ ['--frame-end', Param.FrameEnd] if Param.FrameEnd != '' else null }}"
            - "{{ ['--original-keys', Param.OriginalKeys] if Param.OriginalKeys != '' else null }}"
            - "{{ ['--timing', Param.Timing] if Param.Timing != '' else null }}"
            - "{{ null if Param.KeepOriginal else '--no-keep-original' }}"
            - "{{ null if Param.KeepSpins else '--no-keep-spins' }}"
            - "{{ ['--mode', Param.Mode] if Param.Mode != '' else null }}"
            - "{{ null if Param.KeepScale else '--no-keep-scale' }}"
            - "{{ ['--scale-tolerance', Param.ScaleTolerance] if Param.ScaleTolerance != '' else null }}"
            - "{{ null if Param.ParentInverse else '--no-parent-inverse' }}"
            - "{{ null if Param.CustomMatrices else '--no-custom-matrices' }}"
            - "{{ '--animated' if Param.Animated else null }}"
  - name: Summary
    dependencies:
      - dependsOn: Process
    script:
      actions:
        onRun:
          command: "{{Param.BlenderExecutable}}"
          args:
            - -b
            - "{{ '--factory-startup' if Param.Launcher == 'script' else null }}"
            - --python-exit-code
            - "1"
            - --python
            - "{{Task.File.Summarize}}"
            - --
            - "{{Param.Launcher}}"
            - "{{Param.CliScript}}"
            - "{{Param.Operation}}"
            - "{{Param.OutputDir}}"
            - "{{Param.Files}}"
      embeddedFiles:
        - name: Summarize
          filename: summarize.py
          type: TEXT
          data: |
            # Blender's Python: LAUNCHER CLI_SCRIPT JOB OUTPUT_DIR FILE... after "--". Reads
            # each file's result OUTPUT_DIR/<name>.orientkit.json, writes the CLI's summary of
            # them all to OUTPUT_DIR/orientkit-summary.json and exits with the CLI's status
            # for those records (cli.exit_status of the installed add-on: the enabled
            # extension's, or CLI_SCRIPT's).
            import importlib
            import importlib.util
            import json
            import os
            import sys

            import bpy

            launcher, cli_script, job, output_dir, *files = sys.argv[sys.argv.index("--") + 1 :]
            if launcher == "extension":
                found = [n for n in bpy.context.preferences.addons.keys() if n.endswith(".orientkit")]
                if not found:
                    print("openjd_fail: the orientkit extension is not enabled in this Blender")
                    sys.exit(1)
                cli = importlib.import_module(found[0] + ".cli")
            else:
                spec = importlib.util.spec_from_file_location("orientkit_cli", cli_script)
                cli = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(cli)
            records = []
            for path in files:
                path = os.path.realpath(path)
                stem = os.path.splitext(os.path.basename(path))[0]
                result = os.path.join(output_dir, f"{stem}.orientkit.json")
                record = {"file": path, "ok": False}
                if not os.path.isfile(result):
                    record.update(error=f"no result {result}: its task did not finish", retry=True)
                else:
                    with open(result, encoding="utf-8") as src:
                        found = json.load(src)["files"]
                    if len(found) == 1 and found[0]["file"] == path:
                        record = found[0]
                    else:
                        other = ", ".join(r["file"] for r in found)
                        error = f"{result} is the result of {other}: two inputs named {stem}"
                        record.update(error=error, retry=False)
                records.append(record)
            failed = sum(not record["ok"] for record in records)
            summary = json.dumps({"job": job, "files": records, "failed": failed}, indent=2)
            with open(os.path.join(output_dir, "orientkit-summary.json"), "w") as out:
                out.write(summary + "\n")
            print(summary)
            status = cli.exit_status(records)
            if status == 3:
                print(f"openjd_fail: {failed} of {len(records)} files failed for their input")
            elif status:
                print(f"openjd_fail: {failed} of {len(records)} files failed; a retry may succeed")
            sys.exit(status)
