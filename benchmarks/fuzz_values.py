"""Structure-aware value families of the fuzz corpus: the values a file, a setting or an argument can hold.

Where :mod:`fuzz_corpus` flips bytes and tokens anywhere, these families set one *field* to a value
from a list of edge cases (0, negative, tiny, huge, NaN, infinite, the wrong type, nested thousands
deep, a name with a separator or a newline), seeded by ``(seed, family, number)`` like the others:

* ``c3d_values`` -- ``POINT:RATE``, ``ANALOG:RATE``, ``POINT:SCALE`` of the Intel C3D files;
* ``xsens_rates`` -- ``// Update Rate`` of the MT Manager exports, a constant SampleTimeFine without a
  rate header, ``OutputRate`` of a DOT file;
* ``mvnx_labels`` -- MVNX sensor labels (missing, repeated, long, ``..``, separators, control
  characters, traversal such as ``p/../../../elsewhere/ESCAPED``) and frame indices, run through
  ``export-sensors``; a file written outside ``--out`` is the ``escaped`` defect;
* ``toml_values`` -- placement and device-mapping TOML keys of the wrong type or range, and nesting;
* ``cli_values`` -- every numeric option of the commands set to an edge value;
* ``url_values`` -- the ``xmodalsim://`` URL's rate, sensors, baud and motion list.
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

from fuzz_corpus import DATA, Case, _rng

REPO = Path(__file__).resolve().parent.parent
EDGE_NUMBERS = ["0", "-1", "-5", "0.001", "1e-30", "1e9", "1e300", "1e308", "inf", "-inf", "nan", "10000",
                "10001", "120", "2147483648", "1e-300"]
EDGE_FLOATS = [0.0, -1.0, 0.001, 1e-30, 1e9, 1e30, float("inf"), float("-inf"), float("nan"), 120.0, 1e5, 3e38]
EDGE_LABELS = [None, "", "Pelvis", "p/../../../../elsewhere/ESCAPED", "..", ".", "/etc/passwd", "a\\b",
               "Left&#10;Hand", "tab&#9;x", "L" * 300, "¹", "x" * 64, "C:evil", "con", "  ", "sensor*?<>|"]


def param_offset(data: bytes, group: str, name: str) -> int:
    """Byte offset of the first value of parameter GROUP:NAME of an Intel C3D file (KeyError if absent)."""
    start = (data[0] - 1) * 512
    pos, groups, records = start + 4, {}, []
    while pos + 4 < len(data):
        nlen, gid = struct.unpack("bb", data[pos:pos + 2])
        if nlen == 0:
            break
        label = data[pos + 2:pos + 2 + abs(nlen)].decode("ascii", "replace").upper()
        p = pos + 2 + abs(nlen)
        (step,) = struct.unpack("<h", data[p:p + 2])
        if gid < 0:
            groups[-gid] = label
        else:
            records.append((gid, label, p + 2))
        if step <= 0:
            break
        pos = p + step
    for gid, label, p in records:
        if groups.get(gid) == group and label == name:
            return p + 2 + data[p + 1]
    raise KeyError(f"{group}:{name}")


def c3d_values(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "c3d_values", number)
    path = rng.choice([DATA / "hdm05/c3d/HDM_dg_06-03_03_120.c3d", DATA / "c3d_misc/03_rolling.c3d",
                       DATA / "c3d_misc/FP_Type1.c3d", DATA / "c3d_misc/BTS.c3d"])
    data = bytearray(path.read_bytes())
    edits = []
    for _ in range(rng.choice((1, 1, 2))):
        field = rng.choice(("POINT:RATE", "ANALOG:RATE", "POINT:SCALE", "header rate"))
        value = rng.choice(EDGE_FLOATS)
        if field == "header rate":
            offset = 20
        else:
            try:
                offset = param_offset(bytes(data), *field.split(":"))
            except KeyError:
                continue
        data[offset:offset + 4] = struct.pack("<f", value)
        edits.append(f"{field}={value:g}")
    command = rng.choice(("info", "info", "features"))
    argv = ["info", "{dir}/take.c3d"] if command == "info" else \
        ["features", "{dir}/take.c3d", "--set", "ghat", "--out", "{dir}/f.csv"]
    return Case("c3d_values", number, f"{path.name}: {', '.join(edits) or 'unchanged'}", {"take.c3d": bytes(data)},
                argv)


def xsens_rates(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "xsens_rates", number)
    value = rng.choice(EDGE_NUMBERS)
    kind = rng.choice(("mtmanager", "mtmanager", "constant stf", "dot"))
    if kind == "dot":
        name, text = src["dot"][0]
        data = re.sub(rb"OutputRate:,[^\r\n]*", b"OutputRate:," + value.encode() + b"Hz", text)
    else:
        name, text = src["mtmanager"][0]  # the MTw export: '// Update Rate' and a SampleTimeFine column
        if kind == "constant stf":
            lines = [ln for ln in text.split(b"\n") if b"Update Rate" not in ln]
            data = b"\n".join(lines[:4] + [ln.replace(b",,", b"," + value.encode() + b",", 1) for ln in lines[4:]])
        else:
            data = text.replace(b"100.0Hz", value.encode() + rng.choice((b"Hz", b" Hz", b"hz")))
    return Case("xsens_rates", number, f"{name}: {kind} {value}", {name: data}, ["info", f"{{dir}}/{name}"])


def _mvnx(labels: list, index: str) -> bytes:
    n = len(labels)
    frames = "".join(
        f"<frame index='{index if i == 1 else i}' type='normal'><sensorOrientation>{' '.join(['1 0 0 0'] * n)}"
        f"</sensorOrientation><sensorAcceleration>{' '.join(['0 0 9.81'] * n)}</sensorAcceleration></frame>"
        for i in range(4))
    sensors = "".join("<sensor/>" if label is None else f'<sensor label="{label}"/>' for label in labels)
    return (f"<mvnx><subject frameRate='60'><sensors>{sensors}</sensors><frames>{frames}</frames></subject>"
            "</mvnx>").encode("utf-8")


def mvnx_labels(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "mvnx_labels", number)
    labels = [rng.choice(EDGE_LABELS) for _ in range(rng.randrange(1, 4))]
    index = rng.choice(("1", "1", "1", "¹", "-1", "2147483648", "x"))
    argv = ["export-sensors", "{dir}/take.mvnx", "--out", "{dir}/a/b/c/out"]
    if rng.random() < 0.3:
        argv += ["--stem", rng.choice(("../x", "/tmp/abs", "a/b", "ok", "..", "s" * 120))]

    def prepare(folder: Path) -> None:
        from app.io.xsens.names import body_place
        for target in ("elsewhere", "a/elsewhere", "a/b/elsewhere"):
            (folder / target).mkdir(parents=True)
        for label in labels:  # the folders a traversal label passes through, so an unsanitised name gets out
            if label and "/" in label:
                (folder / "a/b/c/out" / f"take-{body_place(label)}_{label.split('/')[0]}").mkdir(parents=True,
                                                                                                 exist_ok=True)

    return Case("mvnx_labels", number, f"labels {labels!r:.60} index {index}", {"take.mvnx": _mvnx(labels, index)},
                argv, prepare, expect=("take.mvnx", "--stem", "out"), outputs=("a/b/c/out",))


PLACEMENT = (REPO / "resources/placements/hdm05_bones.toml").read_text()
MARKERS = (REPO / "resources/placements/hdm05_markers.toml").read_text()
TOML_VALUES = ["5", "\"abc\"", "[[1], [2], [3]]", "{ a = 1 }", "[nan, 0, 0]", "[inf, 1]", "\"ab\"", "[]",
               "[1, 2]", "[0.0, 0.0, 0.0]", "true", "-1", "1e308", "[\"x\", \"x\"]", "\"x\"",
               "[" * 3000 + "]" * 3000]


def toml_values(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "toml_values", number)
    value = rng.choice(TOML_VALUES)
    name, amc, asf = src["amc"]
    if rng.random() < 0.25:  # a device mapping for an Xsens export
        key = rng.choice(("sensors", "device_id", "name"))
        text = (f"sensors = {value}\n" if key == "sensors" else
                f"[[sensors]]\ndevice_id = {value if key == 'device_id' else chr(34) + '00B40B91' + chr(34)}\n"
                f"name = {value if key == 'name' else chr(34) + 'hip' + chr(34)}\n")
        mtw, data = src["mtmanager"][0]
        return Case("toml_values", number, f"mapping {key} = {value[:30]}", {"m.toml": text.encode(), mtw: data},
                    ["export-sensors", f"{{dir}}/{mtw}", "--out", "{dir}/out", "--mapping", "{dir}/m.toml"],
                    expect=("m.toml",))
    base = rng.choice((PLACEMENT, MARKERS))
    key = rng.choice(("mounting_deg", "origin_weights", "order", "placement", "sensors", "along", "local", "axis",
                      "bone", "limb"))
    if key in ("placement", "sensors"):
        text = f"{key} = {value}\n" + base.split("\n", 1)[1] if key == "placement" else \
            base.split("[[sensors]]")[0] + f"sensors = {value}\n"
    elif key == "order":
        text = re.sub(r"order = \[[^\]]*\]", f"order = {value}", base, count=1)
    elif key == "local" and "local = " in base:
        text = re.sub(r"local = \[[^\]]*\]", f"local = {value}", base, count=1)
    elif key == "axis":
        text = base.replace('axis = "x"', f"axis = {value}", 1)
    else:
        text = base.replace("[[sensors]]\n", f"[[sensors]]\n{key} = {value}\n", 1)
    return Case("toml_values", number, f"placement {key} = {value[:30]}",
                {"p.toml": text.encode(), name: amc, "skeleton.asf": asf},
                ["export-sensors", f"{{dir}}/{name}", "--skeleton", "{dir}/skeleton.asf", "--out", "{dir}/out",
                 "--placements", "{dir}/p.toml"], expect=("p.toml", name, "skeleton.asf"))


CLI_OPTIONS = {  # command line without the option -> options it has
    ("export-sensors", "{dir}/take.amc", "--skeleton", "{dir}/skeleton.asf", "--out", "{dir}/out"): ["--rate"],
    ("features", "{dir}/take.amc", "--skeleton", "{dir}/skeleton.asf", "--set", "ghat", "--out", "{dir}/f.csv"):
        ["--rate"],
    ("record", "--port", "xmodalsim://demo?sensors=1", "--out", "{dir}/take"): ["--rate", "--duration", "--baud"],
    ("simulate-mtx",): ["--rate", "--sensors", "--seed", "--duration", "--corrupt", "--lose", "--baud"],
    ("recognize", "--library", "{dir}/lib", "--set", "ghat", "{dir}/take.amc"):
        ["--window", "--step", "--top", "--speed", "--level", "--rate"],
    ("evaluate", "--out", "{dir}/ev", "--queries", "{dir}/take.amc", "--library", "{dir}/lib"):
        ["--top", "--workers", "--seed", "--mounting-deg", "--mounting-cm", "--limit-per-class"],
    ("demo", "--out", "{dir}/demo"): ["--seed"],
    ("query", "{dir}/take.amc", "--library", "{dir}/lib", "--set", "ghat"):
        ["-k", "--band", "--feedback", "--feedback-weight"],
    ("index", "{dir}/none", "--out", "{dir}/lib"): ["--rate"],
    ("align", "{dir}/a", "{dir}/b"): ["--max-lag"],
}
CLI_VALUES = ["0", "-1", "-3", "nan", "inf", "-inf", "1e9", "1e308", str(10**12), "-0", "1e-300", "4294967296"]


def cli_values(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "cli_values", number)
    base = rng.choice(sorted(CLI_OPTIONS))
    option = rng.choice(CLI_OPTIONS[base])
    value = rng.choice(CLI_VALUES)
    if option in ("-k", "--band", "--feedback", "--top", "--workers", "--seed", "--limit-per-class", "--sensors",
                  "--baud") and not value.lstrip("-").isdigit():
        value = rng.choice(("0", "-1", "-3", str(10**12), "4294967296"))  # argparse refuses the others as types
    name, amc, asf = src["amc"]
    from app.commands._arguments import RULES
    rule = RULES[option.lstrip("-").replace("-", "_")]
    try:
        rule(float(value) if "." in value or "e" in value or "n" in value else int(value), option)
        expect = (option, *[Path(a).name for a in base if "{dir}" in a])  # in range: any file may be at fault
    except Exception:  # noqa: BLE001 -- out of range: the refusal must name the option
        expect = (option,)
    extra = ["--duration", "0.5"] if base[0] == "simulate-mtx" and option != "--duration" else []
    flag = f"{option}{value}" if option == "-k" else f"{option}={value}"  # a value like -inf is not an option
    return Case("cli_values", number, f"{base[0]} {option} {value}", {"take.amc": amc, "skeleton.asf": asf},
                [*base, *extra, flag], expect=expect)


def url_values(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "url_values", number)
    key = rng.choice(("rate", "sensors", "baud", "motion"))
    if key == "motion":
        value = ",".join([rng.choice(("walk", "squat", "jog"))] * rng.choice((1, 2, 65, 2000)))
    else:
        value = rng.choice(CLI_VALUES + ["abc", ""])
    url = f"xmodalsim://demo?{key}={value}"
    return Case("url_values", number, f"{key}={value[:30]}", {},
                ["record", "--port", url, "--out", "{dir}/take", "--duration", "0.5"], expect=("xmodalsim://demo",))


VALUE_FAMILIES = {"c3d_values": c3d_values, "xsens_rates": xsens_rates, "mvnx_labels": mvnx_labels,
                  "toml_values": toml_values, "cli_values": cli_values, "url_values": url_values}
