#!/usr/bin/python3
"""Writes the manifests of this directory: Figs. 5b and 6 with the earlier readings of the six
XCSF options whose defaults became the Java XCSF's (`*_earlier.json`, the previous release's
semantics), and with one Java reading at a time on top of the earlier ones (`*_java_<option>.json`).
Also Figs. 9-10 with the earlier readings, and Fig. 7's 3-DoF Cartesian experiment alone with the defaults and with the earlier readings.
The study seed and experiment names are configs/paper/'s, so trial k pairs with trial k there.

    /usr/bin/python3 research/variants/java/make_variants.py
"""
import copy
import json
import pathlib

HERE = pathlib.Path(__file__).resolve().parent
PAPER = HERE.parents[2] / "configs" / "paper"
EARLIER = {
    "error_over_outputs": "mean",
    "rotation_order": "ascending",
    "mutation_shape": "offspring",
    "ga_trigger": "exceeds",
    "deletion_votes": "updated",
    "containment_tolerance": 1e-12,
}
JAVA = {
    "error_over_outputs": "sum",
    "rotation_order": "descending",
    "mutation_shape": "parent",
    "ga_trigger": "at_least",
    "deletion_votes": "fixed",
    "containment_tolerance": 0.0,
}


def variant(figure, name, xcsf):
    m = json.loads((PAPER / f"{figure}.json").read_text())
    m = copy.deepcopy(m)
    m["study"] = f"{figure}_{name}"
    m["base"].setdefault("xcsf", {}).update(xcsf)
    (HERE / f"{m['study']}.json").write_text(json.dumps(m, indent=2) + "\n")


for figure in ("fig5b", "fig6"):
    variant(figure, "earlier", EARLIER)
    for key, value in JAVA.items():
        variant(figure, f"java_{key}", {**EARLIER, key: value})
# Figs. 9 and 10 with the earlier readings (configs/paper/fig9_10.json has the defaults).
variant("fig9_10", "earlier", EARLIER)

# Fig. 7's 3-DoF Cartesian arm alone, with this release's defaults and with the earlier readings.
fig7 = json.loads((PAPER / "fig7.json").read_text())
fig7["experiments"] = [e for e in fig7["experiments"] if e["name"] == "dof3_cartesian"]
fig7["experiments"][0]["config"]["arm"] = "../../../configs/arms/paper3dof.json"
for name, xcsf in (("fig7_dof3_cartesian", {}), ("fig7_dof3_cartesian_earlier", EARLIER)):
    m = copy.deepcopy(fig7)
    m["study"] = name
    m["base"]["xcsf"].update(xcsf)
    (HERE / f"{name}.json").write_text(json.dumps(m, indent=2) + "\n")
