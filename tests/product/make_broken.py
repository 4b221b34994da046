"""Generates tests/product/broken/*.toml from a valid base model (run once; the files are
committed). Each entry: (file name, text replacement or full text, expected words)."""
from pathlib import Path

BASE = '''schema_version = 1
name = "arm"
gravity = [0.0, -9.81]

[[rigid_body]]
name = "hub"
mass = 2.0
inertia = 0.1
points = {flange = [0.1, 0.0]}

[[elastic_link]]
name = "beam"
length = 1.0
elements = 2
EA = 1.0e7
EI = 1.0e3
mass_per_length = 1.0

[[joint]]
name = "pin"
type = "revolute"
parent = "ground"
child = "hub"
drive = {law = "constant_speed", speed = 2.0}

[[joint]]
name = "fix"
type = "clamp"
parent = "hub"
parent_at = "flange"
child = "beam"

[[point_load]]
name = "tip_force"
body = "beam"
at = "tip"
force = [0.0, -1.0]

[[analysis]]
type = "transient"
t_end = 0.1
dt = 1e-3
'''

CASES = {
    "bad_toml_syntax": ("name = \"arm\"", "name = \"arm"),
    "bad_toml_duplicate_key": ("gravity = [0.0, -9.81]", "gravity = [0.0, -9.81]\ngravity = [0, 0]"),
    "no_schema_version": ("schema_version = 1\n", ""),
    "wrong_schema_version": ("schema_version = 1", "schema_version = 7"),
    "gravity_wrong_length": ("gravity = [0.0, -9.81]", "gravity = [0.0, -9.81, 0.0]"),
    "gravity_string": ("gravity = [0.0, -9.81]", 'gravity = "down"'),
    "unknown_top_key": ("gravity = [0.0, -9.81]", "gravity = [0.0, -9.81]\ngravty = 3"),
    "mass_negative": ("mass = 2.0", "mass = -2.0"),
    "mass_string": ("mass = 2.0", 'mass = "2 kg"'),
    "inertia_negative": ("inertia = 0.1", "inertia = -0.1"),
    "rigid_unknown_key": ("inertia = 0.1", "inertia = 0.1\ncolour = \"red\""),
    "rigid_missing_mass": ("mass = 2.0\n", ""),
    "point_bad": ("flange = [0.1, 0.0]", "flange = [0.1]"),
    "length_zero": ("length = 1.0", "length = 0.0"),
    "length_negative": ("length = 1.0", "length = -1.0"),
    "elements_zero": ("elements = 2", "elements = 0"),
    "elements_float": ("elements = 2", "elements = 2.5"),
    "EA_negative": ("EA = 1.0e7", "EA = -1.0e7"),
    "EI_missing": ("EI = 1.0e3\n", ""),
    "link_missing_mass": ("mass_per_length = 1.0\n", ""),
    "link_unknown_key": ("EI = 1.0e3", "EI = 1.0e3\nyoung = 2e11"),
    "reference_bad": ("EI = 1.0e3", "EI = 1.0e3\nreference = \"secant\""),
    "joint_type_bad": ('type = "revolute"', 'type = "hinge"'),
    "joint_type_missing": ('type = "revolute"\n', ""),
    "joint_parent_unknown": ('parent = "ground"', 'parent = "grund"'),
    "joint_child_unknown": ('child = "beam"', 'child = "bean"'),
    "joint_unknown_key": ('child = "hub"', 'child = "hub"\nlimit = 3.0'),
    "clamp_with_drive": ('child = "beam"', 'child = "beam"\ndrive = {law = "constant_speed", speed = 1.0}'),
    "drive_law_unknown": ('law = "constant_speed"', 'law = "ramp"'),
    "drive_missing_speed": ("speed = 2.0}", "initial = 0.0}"),
    "drive_unknown_key": ("speed = 2.0}", "speed = 2.0, sped = 3.0}"),
    "drive_speed_string": ("speed = 2.0}", 'speed = "fast"}'),
    "point_load_unknown_body": ('body = "beam"', 'body = "boom"'),
    "point_load_bad_node": ('at = "tip"', 'at = "node 9"'),
    "point_load_missing_force": ("force = [0.0, -1.0]\n", ""),
    "point_load_frame_bad": ("force = [0.0, -1.0]", "force = [0.0, -1.0]\nframe = \"world\""),
    "rigid_point_unknown": ('parent_at = "flange"', 'parent_at = "flang"'),
    "duplicate_names": ('name = "fix"', 'name = "pin"'),
    "ground_name": ('name = "hub"\nmass', 'name = "ground"\nmass'),
    "analysis_type_bad": ('type = "transient"', 'type = "dynamic"'),
    "analysis_dt_negative": ("dt = 1e-3", "dt = -1e-3"),
    "analysis_dt_missing": ("dt = 1e-3\n", ""),
    "analysis_t_end_zero": ("t_end = 0.1", "t_end = 0.0"),
    "analysis_unknown_key": ("dt = 1e-3", "dt = 1e-3\nsolver = \"rk4\""),
    "analysis_rho_inf_big": ("dt = 1e-3", "dt = 1e-3\nrho_inf = 1.5"),
    "analysis_formulation_bad": ("dt = 1e-3", "dt = 1e-3\nformulation = \"exact\""),
    "joint_load_unknown_joint": ("[[analysis]]", '[[joint_load]]\nname = "spring"\njoint = "elbow"\nstiffness = 10.0\n\n[[analysis]]'),
    "joint_load_negative_stiffness": ("[[analysis]]", '[[joint_load]]\nname = "spring"\njoint = "pin"\nstiffness = -10.0\n\n[[analysis]]'),
    "joint_load_kp_without_target": ("[[analysis]]", '[[joint_load]]\nname = "pd"\njoint = "pin"\nkp = 10.0\n\n[[analysis]]'),
    "section_not_table": ("[[rigid_body]]", "rigid_body = 3\n[[rigid_bodyy]]"),
    "nan_value": ("mass = 2.0", "mass = nan"),
    "many_problems": None,  # several at once
    "empty_file": "",
    "not_utf8": b"\xff\xfe schema_version = 1",
}

MANY = (BASE.replace("mass = 2.0", "mass = -2.0").replace("length = 1.0", "length = \"long\"")
        .replace('child = "beam"', 'child = "bean"').replace("dt = 1e-3", "dt = 0.0"))


def main():
    out = Path(__file__).parent / "broken"
    out.mkdir(exist_ok=True)
    (out.parent / "valid_base.toml").write_text(BASE)
    for name, case in CASES.items():
        if case is None:
            text = MANY
        elif isinstance(case, (str, bytes)):
            text = case
        else:
            old, new = case
            assert old in BASE, (name, old)
            text = BASE.replace(old, new, 1)
        p = out / f"{name}.toml"
        if isinstance(text, bytes):
            p.write_bytes(text)
        else:
            p.write_text(text)


if __name__ == "__main__":
    main()
