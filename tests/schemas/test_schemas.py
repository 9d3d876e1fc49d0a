"""The wire contract: schemas/ against the examples, the invalid examples and the parser.

usage: test_schemas.py SCHEMAS_DIR EXAMPLES_DIR RECOAT_BINARY
"""
import json
import pathlib
import subprocess
import sys
import tempfile

import jsonschema

schemas, examples, recoat = map(pathlib.Path, sys.argv[1:4])
spec_schema = json.loads((schemas / "recoating-spec.schema.json").read_text())
metrics_schema = json.loads((schemas / "metrics.schema.json").read_text())
for s in (spec_schema, metrics_schema):
    jsonschema.Draft202012Validator.check_schema(s)
custom_schema = json.loads((schemas / "custom-spec.schema.json").read_text())
jsonschema.Draft202012Validator.check_schema(custom_schema)
packing_schema = json.loads((schemas / "packing-spec.schema.json").read_text())
jsonschema.Draft202012Validator.check_schema(packing_schema)
spec = jsonschema.Draft202012Validator(spec_schema)
by_kind = {"custom": jsonschema.Draft202012Validator(custom_schema),
           "packing": jsonschema.Draft202012Validator(packing_schema)}
failures = []

# 1. Every example validates against the schema and the parser.
for f in sorted(examples.glob("*.json")):
    doc = json.loads(f.read_text())
    errors = list(by_kind.get(doc.get("kind"), spec).iter_errors(doc))
    if errors:
        failures.append(f"{f.name}: schema: {errors[0].message}")
    r = subprocess.run([recoat, "validate", f], capture_output=True, text=True)
    if r.returncode != 0:
        failures.append(f"{f.name}: recoat validate: {r.stderr.strip()}")

# 2. Each invalid example fails, in the schema and in the parser, for the field its name gives.
for f in sorted((schemas / "examples" / "invalid").glob("*.json")):
    field = f.stem
    doc = json.loads(f.read_text())
    paths = [".".join(str(p) for p in e.absolute_path) for e in spec.iter_errors(doc)]
    # An unknown key is reported by the schema on its parent object.
    parent = field.rsplit(".", 1)[0] if "." in field else ""
    if not any(p == field or (p == parent and "additional" in m.message.lower())
               for p, m in zip(paths, spec.iter_errors(doc))):
        failures.append(f"{f.name}: schema did not refuse {field} (errors at {paths})")
    r = subprocess.run([recoat, "validate", f], capture_output=True, text=True)
    if r.returncode != 2 or f"  {field} = " not in r.stderr:
        failures.append(f"{f.name}: recoat validate exit {r.returncode}, stderr: {r.stderr.strip()}")

# 3. The parser knows every field the schema declares: a spec with each leaf set to its
#    default (or a valid value) is accepted.
def fill(schema):
    if schema.get("type") == "object" or "properties" in schema:
        return {k: fill(v) for k, v in schema.get("properties", {}).items()}
    if "default" in schema:
        return schema["default"]
    if "const" in schema:
        return schema["const"]
    if "enum" in schema:
        return schema["enum"][0]
    t = schema.get("type")
    t = t[0] if isinstance(t, list) else t
    if t == "boolean":
        return False
    if t == "string":
        return "x"
    lo = schema.get("minimum", schema.get("exclusiveMinimum", 0))
    hi = schema.get("maximum", schema.get("exclusiveMaximum", lo + 2))
    return (lo + hi) / 2 if t == "number" else int(lo) + 1
full = fill(spec_schema)
full["powder"]["particles"] = 1000
full["bed"].update(length=1e-3, width=0.3e-3, nominal_thickness=100e-6, reservoir_length=1e-3)
full["metrics"].update(ray_spacing=2.5e-6, profile_cell=50e-6, bin_size=100e-6, sublayer_thickness=50e-6)
full["metrics"]["window"] = {"x0": 0.2e-3, "x1": 0.8e-3}
for law in ("contact", "substrate", "blade"):
    full[law].update(surface_energy=1e-4, hamaker=40e-20, cutoff_force_fraction=0.01, stiffness=None, restitution=0.4,
                     friction=0.4, tangential_stiffness_ratio=0.79)
full["blade"].update(speed=0.01, gap=10e-6, thickness=200e-6, height=1e-3)
full["numerics"].update(time_step=0, skin=0, max_relative_overlap=1.0)
full["process"].update(dose=0, settle_speed=2e-3, max_settle_time=0.2, piston_speed=5e-3, blade_travel_past_bed=5e-4)
for e in spec.iter_errors(full):
    failures.append(f"filled spec violates the schema at {list(e.absolute_path)}: {e.message}")
with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as t:
    json.dump(full, t)
r = subprocess.run([recoat, "validate", t.name], capture_output=True, text=True)
if r.returncode != 0:
    failures.append("the parser refuses a spec with every schema field set:\n" + r.stderr)

# 4. The metrics recoat analyze writes match the metrics schema.
with tempfile.TemporaryDirectory() as d:
    csv = pathlib.Path(d) / "p.csv"
    csv.write_text("x,y,z,r\n" + "".join(f"{50e-6 + 100e-6 * i},{50e-6},{20e-6},{20e-6}\n" for i in range(4)))
    subprocess.run([recoat, "analyze", csv, "--nominal-thickness", "100e-6", "--window", "0:400e-6,0:100e-6",
                    "-o", d], check=True, capture_output=True)
    for e in jsonschema.Draft202012Validator(metrics_schema).iter_errors(json.loads((pathlib.Path(d) / "metrics.json").read_text())):
        failures.append(f"analyze metrics.json violates the schema: {e.message}")

# 5. The expected metrics of the examples match it, also with a lost particle listed (the runs
#    that wrote them lost none), and an entry without its position does not.
metrics = jsonschema.Draft202012Validator(metrics_schema)
for f in sorted((examples / "expected").glob("*.metrics.json")):
    doc = json.loads(f.read_text())
    for e in metrics.iter_errors(doc):
        failures.append(f"expected/{f.name} violates the metrics schema: {e.message}")
    doc["particles"]["lost"] = 1
    doc["particles"]["lost_particles"] = [{"id": 38, "time": 0.19, "position": [-1.4e-3, 7e-5, 6.7e-4],
                                           "velocity": [-0.104, -8e-4, -0.011]}]
    for e in metrics.iter_errors(doc):
        failures.append(f"expected/{f.name} with a lost particle violates the metrics schema: {e.message}")
    del doc["particles"]["lost_particles"][0]["position"]
    if metrics.is_valid(doc):
        failures.append("the metrics schema accepts a lost particle without its position")

assert not failures, "\n".join(failures)
print("schemas agree with the examples, the invalid examples and the parser")
