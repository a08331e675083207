"""The farm templates' option lists against the add-on's one declaration of each option
(addon/jobs.py, read from the installed add-on in Blender by blender_side.py `options`): the
OpenJD template's parameters (farm/openjd/orientkit-batch.yaml) and the Flamenco job type's
settings (farm/flamenco/orientkit-batch.js) hold every option of every operation and nothing
else, hold no default of their own (empty: the operation's default; a boolean: the declared
default), name exactly the declared choices, and pass each option to the CLI by its flag.
"""

import json
import re

import yaml
from conftest import TEMPLATE, blender
from test_flamenco import JOB_TYPE_SCRIPT, SAME

# Parameters that are not options of an operation: the files, the Blender, the owners.
NOT_OPTIONS = {"Files", "OutputDir", "Launcher", "CliScript", "ChunkSize", "BlenderExecutable"}
NOT_OPTIONS |= {"Operation", "Objects", "Bones"}


def camel(name):
    return "".join(part.title() for part in name.split("_"))


def declared(tmp_path):
    out = tmp_path / "options.json"
    blender("options", "--json", out)
    return json.loads(out.read_text())


def flags(name, option):
    """The CLI flag a template passes for an option set away from its default."""
    if option["kind"] == "bool":
        return "--" + ("no-" if option["default"] else "") + name.replace("_", "-")
    return "--" + name.replace("_", "-")


def test_templates_hold_every_declared_option(installed, tmp_path):
    found = declared(tmp_path)
    options = found["options"]
    template = yaml.safe_load(TEMPLATE.read_text())
    parameters = {p["name"]: p for p in template["parameterDefinitions"]}
    assert parameters["Operation"]["allowedValues"] == found["operations"]
    assert sorted(set(parameters) - NOT_OPTIONS) == sorted(camel(name) for name in options)
    assert {SAME[camel(name)] for name in options} == set(options)
    process = json.dumps(template["steps"][0]["script"]["actions"]["onRun"]["args"])
    script = JOB_TYPE_SCRIPT.read_text()
    for name, option in options.items():
        parameter = parameters[camel(name)]
        if option["kind"] == "bool":
            assert (parameter["type"], parameter["default"]) == ("BOOL", option["default"]), name
        else:
            assert (parameter["type"], parameter["default"]) == ("STRING", ""), name
            assert "allowedValues" not in parameter, name
        if option["choices"]:
            named = set(re.findall(r"\b[A-Z][A-Z_]+\b", parameter["description"]))
            assert named == set(option["choices"]), name
        flag = flags(name, option)
        assert f"'{flag}'" in process, (name, flag)
        assert f'"{flag}"' in script, (name, flag)


def test_flamenco_settings_are_the_declared_options(installed, tmp_path):
    options = declared(tmp_path)["options"]
    source = JOB_TYPE_SCRIPT.read_text()
    for name, option in options.items():
        match = re.search(r'\{ key: "' + name + r'", type: "(\w+)", default: ([^,]+),', source)
        assert match, name
        kind, default = match.groups()
        if option["kind"] == "bool":
            assert (kind, default) == ("bool", json.dumps(option["default"])), name
        else:
            assert (kind, default) == ("string", '""'), name
        if option["choices"]:
            described = re.search(r'\{ key: "' + name + r'".*?description: "([^"]*)"', source, re.S)
            named = set(re.findall(r"\b[A-Z][A-Z_]+\b", described.group(1)))
            assert named == set(option["choices"]), name
