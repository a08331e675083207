// A stand-in for Flamenco Manager's job compiler, enough to compile a job type script under
// Node: the script runs in a fresh context with the globals the Manager gives it (print, alert,
// author.Task/author.Command, path.basename/dirname/join/stem, process.cwd/platform), in strict
// mode as the Manager compiles it, then its compileJob(job) authors the tasks.
//
//   node flamenco_harness.js JOB_TYPE_SCRIPT SUBMITTED_JOB_JSON
//
// SUBMITTED_JOB_JSON: {"name": ..., "settings": {...}} as submitted (the Manager passes the
// settings on as given: no JOB_TYPE defaults filled in). Prints {"jobType": JOB_TYPE, "tasks":
// [{name, type, commands: [{name, parameters, totalStepCount}], dependencies: [task names]}]}
// as JSON; a compile error (what compileJob throws) prints {"error": "..."} and exits 1.
//
// This checks the job the script compiles, not a running Manager or Worker.

"use strict";

const fs = require("fs");
const nodePath = require("path");
const vm = require("vm");

// The Manager's path module wraps its crosspath package: forward slashes in, forward out.
const flamencoPath = {
    basename: (p) => nodePath.posix.basename(p),
    dirname: (p) => nodePath.posix.dirname(p),
    join: (...parts) => nodePath.posix.join(...parts),
    stem: (p) => {
        const base = nodePath.posix.basename(p);
        const ext = nodePath.posix.extname(base);
        return ext ? base.slice(0, -ext.length) : base;
    },
};

function authorModule(log) {
    return {
        Task(name, type) {
            name = String(name).trim();
            type = String(type).trim();
            if (name === "") throw new Error("author.Task(name, type): name is required");
            if (type === "") throw new Error("author.Task(name, type): type is required");
            const task = { name, type, priority: 50, commands: [], dependencies: [] };
            task.addCommand = (command) => { task.commands.push(command); };
            task.addDependency = (other) => { task.dependencies.push(other); };
            return task;
        },
        Command(name, parameters, totalStepCount) {
            return { name, parameters, totalStepCount: totalStepCount || 0 };
        },
    };
}

function main(argv) {
    const [script, submittedPath] = argv;
    const submitted = JSON.parse(fs.readFileSync(submittedPath, "utf8"));
    const log = [];
    const context = vm.createContext({
        print: (...args) => log.push(args.map(String).join(" ")),
        alert: (...args) => log.push(args.map(String).join(" ")),
        author: authorModule(log),
        path: flamencoPath,
        process: { cwd: () => process.cwd(), platform: process.platform },
    });
    const source = fs.readFileSync(script, "utf8");
    // const/let at the top level stay in the script's scope: read JOB_TYPE through the script.
    vm.runInContext(`"use strict";\n${source}\n;globalThis.__jobType = JOB_TYPE;`, context, {
        filename: script,
    });
    const tasks = [];
    const job = {
        name: submitted.name || "job",
        settings: submitted.settings || {},
        metadata: submitted.metadata || {},
        created: new Date(0),
        addTask: (task) => { tasks.push(task); },
    };
    try {
        context.compileJob(job);
    } catch (error) {
        process.stdout.write(JSON.stringify({ error: String(error), log }) + "\n");
        return 1;
    }
    const compiled = tasks.map((task) => ({
        name: task.name,
        type: task.type,
        commands: task.commands,
        dependencies: task.dependencies.map((d) => d.name),
    }));
    process.stdout.write(
        JSON.stringify({ jobType: context.__jobType, tasks: compiled, log }) + "\n");
    return 0;
}

process.exitCode = main(process.argv.slice(2));
