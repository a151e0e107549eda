#!/usr/bin/python3
"""Checks that configs/manifest.schema.json and the engine agree on what a manifest is.

    /usr/bin/python3 tests/schema/check_schema.py --engine build/release/cli/xcsf-arm [--source .]

Run it with /usr/bin/python3: it is written for the Debian package python3-jsonschema 4.10
(scripts/setup.sh installs it); the `python3` first on PATH on the development machines is a
different interpreter, without the Debian packages. Without jsonschema it exits 77, which ctest
reports as skipped.

The schema is written by `xcsf-arm schema` from the engine's option descriptions, and a test
(reference.schema_current) fails when the committed file differs from it; this checks what the
generation could get wrong. In order:
  1. the schema is a valid JSON Schema (draft 2020-12);
  2. the defaults the schema states are the engine's: a manifest whose base spells out every
     default resolves to the same configuration hash as an empty base;
  3. every shipped manifest (configs/**/*.json except this schema and configs/arms/, and the
     research variants research/variants/*.json) is accepted by the schema and by `xcsf-arm
     validate`; every trial configuration (research/trials/*.json, for `xcsf-arm trial --config`)
     by the schema's trialConfig and, as a manifest's base, by the engine; every arm file under
     configs/arms/ by the schema's armObject and by `xcsf-arm arm`;
  4. tests/schema/examples: valid/ must be accepted by both the schema and the engine (exit 0);
     invalid/ rejected by both (engine exit 2), the engine naming every pointer index.json lists
     (or one below it) and the schema reporting an error at it or below it (an unknown or
     missing key counts as an error at the key's pointer); engine_only/ accepted by
     the schema and rejected by the engine (the rules a schema cannot express, listed in the
     schema's description), again with the pointers of index.json.
Examples listed under "known_engine_bugs" in index.json state the correct expectation and are
expected to fail it; they are reported, and the check fails once one passes (so it gets moved).
"""

import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

SKIP = 77
EXIT_OK, EXIT_BAD_INPUT = 0, 2

try:
    import jsonschema
except ImportError:
    print("SKIP: the jsonschema module is missing; run this with /usr/bin/python3 after "
          "`apt-get install python3-jsonschema` (scripts/setup.sh)")
    sys.exit(SKIP)


def escape(token):
    return str(token).replace("~", "~0").replace("/", "~1")


def pointer(path):
    """The RFC 6901 pointer of a jsonschema error path ('' for the root)."""
    return "".join("/" + escape(t) for t in path)


def at_or_below(p, ancestor):
    """Whether pointer `p` is `ancestor` or inside it."""
    return p == ancestor or p.startswith(ancestor + "/")


def error_pointers(errors):
    """The pointers of the fields that schema errors are about, through anyOf branches: an unknown
    key, a missing key or a bad property name is named by its own pointer, not its object's."""
    for e in errors:
        at = pointer(e.absolute_path)
        if e.validator == "additionalProperties" and isinstance(e.instance, dict):
            known = e.schema.get("properties", {})
            yield from (at + "/" + escape(k) for k in e.instance if k not in known)
        elif e.validator == "required" and isinstance(e.instance, dict):
            yield from (at + "/" + escape(k) for k in e.validator_value if k not in e.instance)
        elif "propertyNames" in list(e.absolute_schema_path)[-2:]:
            yield at + "/" + escape(e.instance)
        else:
            yield at
        yield from error_pointers(e.context or [])


class Checker:
    def __init__(self, engine, source):
        self.engine = engine
        self.source = source
        self.failures = []
        self.schema_path = os.path.join(source, "configs", "manifest.schema.json")
        with open(self.schema_path) as f:
            self.schema = json.load(f)
        self.examples = os.path.join(source, "tests", "schema", "examples")
        with open(os.path.join(self.examples, "index.json")) as f:
            self.index = json.load(f)

    def fail(self, what):
        self.failures.append(what)

    # -- running the engine ------------------------------------------------------------------

    def run(self, *args):
        p = subprocess.run([self.engine, *args], capture_output=True, text=True, timeout=60)
        return p.returncode, p.stdout, p.stderr

    def validate(self, path):
        return self.run("validate", path)

    # -- 1. the schema's own consistency -----------------------------------------------------

    def check_schema_itself(self):
        jsonschema.Draft202012Validator.check_schema(self.schema)
        self.validator = jsonschema.Draft202012Validator(self.schema)
        defs = self.schema["$defs"]
        resolver = jsonschema.RefResolver.from_schema(self.schema)
        self.arm_validator = jsonschema.Draft202012Validator(defs["armObject"], resolver=resolver)
        self.trial_validator = jsonschema.Draft202012Validator(defs["trialConfig"],
                                                               resolver=resolver)


    # -- 2. the schema's defaults are the engine's --------------------------------------------

    def defaults_of(self, sub):
        if "default" in sub:
            return sub["default"]
        target = self.schema["$defs"][sub["$ref"][len("#/$defs/"):]]
        return {k: self.defaults_of(s) for k, s in target["properties"].items()
                if "default" in s or "$ref" in s}

    def check_defaults(self, tmp):
        trial = self.schema["$defs"]["trialConfig"]["properties"]
        base = {k: self.defaults_of(s) for k, s in trial.items() if k != "seed"}
        hashes = []
        for name, doc in (("empty", {"study": "defaults"}),
                          ("spelled_out", {"study": "defaults", "base": base})):
            path = os.path.join(tmp, name + ".json")
            with open(path, "w") as f:
                json.dump(doc, f)
            rc, out, err = self.validate(path)
            if rc != EXIT_OK:
                self.fail(f"defaults: the engine rejects the schema's defaults:\n{err}")
                return
            hashes.append(out.split("[config ")[1].split("]")[0])
        if hashes[0] != hashes[1]:
            self.fail("defaults: the schema's defaults resolve to config %s, the engine's to %s"
                      % (hashes[1], hashes[0]))

    # -- 3. shipped configurations ------------------------------------------------------------

    def check_shipped(self):
        configs = os.path.join(self.source, "configs")
        research = os.path.join(self.source, "research")
        arms_dir = os.path.join(configs, "arms") + os.sep
        files = sorted(glob.glob(os.path.join(configs, "**", "*.json"), recursive=True))
        manifests = [f for f in files if f != self.schema_path and not f.startswith(arms_dir)]
        manifests += sorted(glob.glob(os.path.join(research, "variants", "*.json")))
        arms = [f for f in files if f.startswith(arms_dir)]
        trial_configs = sorted(glob.glob(os.path.join(research, "trials", "*.json")))
        # Trial configurations (xcsf-arm trial --config): the schema's trialConfig, and the engine
        # through a manifest whose base is the file.
        for path in trial_configs:
            for problem in self.expect_schema(path, self.trial_validator, accept=True):
                self.fail(problem)
            with open(path) as f:
                wrapped = {"study": "shipped", "base": json.load(f)}
            with tempfile.TemporaryDirectory() as tmp:
                manifest = os.path.join(tmp, "manifest.json")
                with open(manifest, "w") as f:
                    json.dump(wrapped, f)
                rc, _, err = self.validate(manifest)
            if rc != EXIT_OK:
                self.fail(f"{path}: the engine rejects a shipped trial configuration "
                          f"(exit {rc}):\n{err}")
        for path in manifests:
            for problem in self.expect_schema(path, self.validator, accept=True):
                self.fail(problem)
            rc, _, err = self.validate(path)
            if rc != EXIT_OK:
                self.fail(f"{path}: the engine rejects a shipped manifest (exit {rc}):\n{err}")
        for path in arms:
            for problem in self.expect_schema(path, self.arm_validator, accept=True):
                self.fail(problem)
            with open(path) as f:
                dof = sum(1 for j in json.load(f)["joints"] if j.get("active", True))
            rc, _, err = self.run("arm", "--arm", path, "--q=" + ",".join(["0"] * dof))
            if rc != EXIT_OK:
                self.fail(f"{path}: the engine rejects a shipped arm (exit {rc}):\n{err}")
        return len(manifests), len(trial_configs), len(arms)

    def expect_schema(self, path, validator, accept, pointers=()):
        with open(path) as f:
            doc = json.load(f)
        errors = sorted(set(error_pointers(validator.iter_errors(doc))))
        if accept and errors:
            msgs = [f"{pointer(e.absolute_path) or '/'}: {e.message}"
                    for e in validator.iter_errors(doc)]
            return [f"{path}: the schema rejects it:\n  " + "\n  ".join(msgs)]
        if not accept and not errors:
            return [f"{path}: the schema accepts it"]
        wanted = ["" if p == "/" else p for p in pointers if p.startswith("/")]
        return [f"{path}: no schema error at or below {p or '/'} (errors at {errors})"
                for p in wanted if not any(at_or_below(e, p) for e in errors)]

    # -- 4. examples --------------------------------------------------------------------------

    def check_example(self, kind, path):
        """The problems of one example (empty when it behaves as expected)."""
        name = os.path.basename(path)
        expected = self.index.get(kind, {}).get(name, [])
        problems = self.expect_schema(path, self.validator, accept=(kind != "invalid"),
                                      pointers=expected if kind == "invalid" else ())
        rc, _, err = self.validate(path)
        if kind == "valid":
            if rc != EXIT_OK:
                problems.append(f"{path}: the engine rejects it (exit {rc}):\n{err}")
            return problems
        if rc != EXIT_BAD_INPUT:
            problems.append(f"{path}: the engine exits {rc}, not {EXIT_BAD_INPUT}:\n{err}")
            return problems
        named = [line.strip()[len(path) + 2:] for line in err.splitlines()
                 if line.strip().startswith(path + ": ")]
        for p in expected:
            if p.startswith("/"):
                found = any(at_or_below(n.split(": ")[0], p) for n in named)
            else:
                found = p in err
            if not found:
                problems.append(f"{path}: the engine does not name {p}:\n{err}")
        return problems

    def check_examples(self):
        counts = {}
        jobs = []
        for kind in ("valid", "invalid", "engine_only"):
            files = sorted(glob.glob(os.path.join(self.examples, kind, "*.json")))
            counts[kind] = len(files)
            names = {os.path.basename(f) for f in files}
            if kind != "valid":
                listed = set(self.index.get(kind, {}))
                for missing in sorted(names - listed):
                    self.fail(f"index.json: {kind}/{missing} has no expected pointers")
                for extra in sorted(listed - names):
                    self.fail(f"index.json: {kind}/{extra} does not exist")
            jobs += [(kind, f) for f in files]
        known = self.index.get("known_engine_bugs", {})
        with ThreadPoolExecutor(max_workers=2) as pool:
            results = list(pool.map(lambda job: self.check_example(*job), jobs))
        for (kind, path), problems in zip(jobs, results):
            key = f"{kind}/{os.path.basename(path)}"
            if key in known:
                if problems:
                    print(f"known engine bug (expected failure): {key}: {known[key]}\n  "
                          + problems[0].splitlines()[0])
                else:
                    self.fail(f"{key} now passes: remove it from known_engine_bugs in index.json")
            else:
                for p in problems:
                    self.fail(p)
        for key in known:
            kind, _, name = key.partition("/")
            if not os.path.exists(os.path.join(self.examples, kind, name)):
                self.fail(f"index.json: known_engine_bugs names {key}, which does not exist")
        return counts


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--engine", required=True, help="the xcsf-arm binary")
    parser.add_argument("--source", default=os.path.join(os.path.dirname(__file__), "..", ".."),
                        help="the repository root")
    args = parser.parse_args()
    if not os.access(args.engine, os.X_OK):
        print(f"FAIL: the engine {args.engine} does not exist or is not executable (build xcsf-arm)")
        return 1
    checker = Checker(os.path.abspath(args.engine), os.path.abspath(args.source))
    checker.check_schema_itself()
    with tempfile.TemporaryDirectory() as tmp:
        checker.check_defaults(tmp)
    manifests, trial_configs, arms = checker.check_shipped()
    counts = checker.check_examples()
    print(f"shipped: {manifests} manifest(s), {trial_configs} trial configuration(s), "
          f"{arms} arm file(s); examples: " +
          ", ".join(f"{n} {k}" for k, n in counts.items()))
    for f in checker.failures:
        print("FAIL: " + f)
    if checker.failures:
        print(f"{len(checker.failures)} failure(s)")
        return 1
    print("schema and engine agree")
    return 0


if __name__ == "__main__":
    sys.exit(main())
