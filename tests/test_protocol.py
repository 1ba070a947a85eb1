"""Protocol files (softbond.inputs.protocol)."""

from __future__ import annotations

from pathlib import Path

import pytest

import softbond as sb
from softbond.inputs.protocol import load_protocol, loads_protocol

EXAMPLES = Path(__file__).parent.parent / "examples"

GOOD = """
kappa = 1e-3
preset = "gelatin-5pct"
[bonds]
gamma_hat = 0.0
[initial]
state = "steady"
V_hat = 5.0
[solver]
dt = 0.02
max_steps = 1000
[[segment]]
kind = "slide"
V_hat = 2.0
duration = 10.0
[[segment]]
kind = "hold"
duration_relax = 0.5
"""


def test_good_protocol_parses():
    spec = loads_protocol(GOOD, "p.toml")
    assert spec.kappa == 1e-3
    assert spec.params == sb.preset("gelatin-5pct").replace(gamma_hat=0.0)
    assert spec.initial == "steady" and spec.initial_V_hat == 5.0
    assert spec.segments == (sb.slide(2.0, 10.0), sb.hold(500.0))   # 0.5 t* = 500 tau_w
    assert spec.solver == {"dt": 0.02, "max_steps": 1000}
    assert spec.total_time == pytest.approx(510.0)
    assert spec.slide_hold_slide is None


def test_slide_hold_slide_protocol():
    spec = loads_protocol("""
kappa = 0.01
[slide_hold_slide]
V_hat = 1.0
hold_times_relax = [0.01, 0.1]
reslide_duration = 30
""")
    s = spec.slide_hold_slide
    assert s.V_hat == 1.0 and s.hold_times == pytest.approx((1.0, 10.0))
    assert s.reslide_duration == 30.0
    assert spec.params == sb.preset("base") and spec.initial == "steady"


def test_a_preset_is_a_whole_experiment_its_kappa_included():
    # the protocol's preset gives what --preset gives: gelatin-5pct's kappa is
    # tau_w/t* = 1 us / (1.77 kPa / (230 kPa/m * 0.243 mm/s)) of its scales
    spec = loads_protocol(GOOD.replace("kappa = 1e-3\n", ""), "p.toml")
    assert spec.kappa == pytest.approx(1e-6 * 230e3 * 2.43e-4 / 1770.0, rel=1e-12)
    assert spec.experiment.provenance("kappa").startswith("system")
    # the file's own kappa is more specific than its own preset's
    spec = loads_protocol(GOOD, "p.toml")
    assert spec.kappa == 1e-3 and spec.experiment.provenance("kappa") == "file p.toml"
    assert spec.experiment.provenance("gamma_hat") == "file p.toml [bonds]"
    assert spec.experiment.provenance("u_w") == "preset gelatin-5pct"


def test_flags_override_the_protocol_and_a_command_line_experiment_must_agree():
    flags = {"kappa": (2e-3, "--kappa"), "gamma_hat": (0.5, "--gamma-hat")}
    spec = loads_protocol(GOOD, "p.toml", flags=flags)
    assert spec.kappa == 2e-3 and spec.params.gamma_hat == 0.5
    assert spec.experiment.provenance("kappa") == "flag --kappa"
    assert spec.experiment.provenance("gamma_hat") == "flag --gamma-hat"
    text = GOOD.replace('preset = "gelatin-5pct"\n', "")
    with pytest.raises(sb.ConfigError, match=r"kappa = 0\.001, but --preset gelatin-5pct gives "
                                             r"kappa = 3\.1576") as info:
        loads_protocol(text, "p.toml", sb.experiment("gelatin-5pct"),
                       origin="--preset gelatin-5pct")
    assert info.value.key == "kappa" and info.value.value == 1e-3
    with pytest.raises(sb.ConfigError, match="both give the base parameter set"):
        loads_protocol(GOOD, "p.toml", sb.experiment("base"), origin="--preset base")
    with pytest.raises(sb.ParameterError, match=r"--kappa: kappa .* must be > 0 and <= 1e\+06"):
        loads_protocol(GOOD, "p.toml", flags={"kappa": (-1.0, "--kappa")})


@pytest.mark.parametrize("name", ["stop-and-relax.toml", "slide-hold-slide.toml",
                                  "load-from-rest.toml"])
def test_examples_parse(name):
    spec = load_protocol(EXAMPLES / name)
    assert spec.total_time > 0


def _edit(text, old, new):
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize("text,needle", [
    (GOOD.replace("kappa = 1e-3\n", "").replace('"gelatin-5pct"', '"base"'),
     "kappa: missing"),
    (_edit(GOOD, "kappa = 1e-3", "kappa = -1"), "kappa: must be > 0"),
    (_edit(GOOD, "kappa = 1e-3", "kappa = 'x'"), "kappa: must be a number"),
    (_edit(GOOD, 'preset = "gelatin-5pct"', 'preset = "nope"'), "unknown preset"),
    (_edit(GOOD, "gamma_hat = 0.0", "gama_hat = 0.0"), "gama_hat"),
    (_edit(GOOD, "gamma_hat = 0.0", "gamma_hat = -1.0"), "gamma_hat"),
    (_edit(GOOD, 'state = "steady"', 'state = "moving"'), "initial.state"),
    (_edit(GOOD, "V_hat = 5.0", "V_hat = 0"), "initial.V_hat: must be > 0"),
    (_edit(GOOD, "dt = 0.02", "dtt = 0.02"), "solver.dtt: unknown key (did you mean 'dt'?)"),
    (_edit(GOOD, "max_steps = 1000", "max_steps = 1.5"), "solver.max_steps"),
    (_edit(GOOD, 'kind = "slide"', 'kind = "push"'), "segment[0].kind"),
    (_edit(GOOD, "V_hat = 2.0", "V_hat = -2.0"), "segment[0].V_hat: must be >= 0"),
    (_edit(GOOD, "duration = 10.0", "duration = 0"), "segment[0].duration: must be > 0"),
    (_edit(GOOD, "duration_relax = 0.5", "duration_relax = 0.5\nV_hat = 1.0"), "segment[1].V_hat"),
    (_edit(GOOD, "duration_relax = 0.5", "duration_relax = 0.5\nduration = 3"),
     "segment[1].duration: give duration"),
    (_edit(GOOD, "duration = 10.0", "durations = 10.0"), "segment[0].durations"),
    (GOOD + "\n[slide_hold_slide]\nV_hat = 1.0\nhold_times = [1]\n", "not both"),
    ("kappa = 1\n", "either [[segment]]"),
    ("kappa = 1\n[slide_hold_slide]\nV_hat = 1.0\nhold_times = []\n", "hold_times"),
    ("kappa = 1\n[slide_hold_slide]\nV_hat = 1.0\nhold_times = [1, -2]\n", "hold_times[1]"),
    ("kappa = 1\nfoo = 2\n", "foo: unknown key"),
    ("kappa = = 1\n", "not valid TOML"),
])
def test_bad_protocols_name_file_and_key(text, needle):
    with pytest.raises(sb.ConfigError) as exc:
        loads_protocol(text, "bad.toml")
    msg = str(exc.value)
    assert msg.startswith("bad.toml: ")
    assert needle in msg


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(sb.ConfigError, match="cannot read"):
        load_protocol(tmp_path / "none.toml")
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(sb.ConfigError, match="UTF-8"):
        load_protocol(f)


# -- found by fuzz/fuzz_readers.py ------------------------------------------------------
@pytest.mark.parametrize("text,needle", [
    # TypeError (a keyword argument of StrongBondParams.replace itself)
    ("kappa = 1\n[bonds]\n_source = 1\n[[segment]]\nkind = 'hold'\nduration = 1\n",
     "bonds._source: unknown key"),
    ("kappa = 1\n[bonds]\nself = 1\n[[segment]]\nkind = 'hold'\nduration = 1\n",
     "bonds.self: unknown key"),
    # OverflowError
    ("kappa = 1" + "0" * 400 + "\n[[segment]]\nkind = 'hold'\nduration = 1\n",
     "kappa: must be finite"),
    ("kappa = 1\n[[segment]]\nkind = 'hold'\nduration = 1" + "0" * 400 + "\n",
     "segment[0].duration: must be finite"),
    # a duration of inf tau_w: ParameterError without the file's name
    ("kappa = 1e-300\n[[segment]]\nkind = 'hold'\nduration_relax = 1e300\n",
     "segment[0].duration_relax: 1e+300 / kappa = inf tau_w"),
    # hold times and re-slide duration of inf tau_w: accepted
    ("kappa = 1e-300\n[slide_hold_slide]\nV_hat = 1\nhold_times_relax = [1, 1e300]\n",
     "slide_hold_slide.hold_times_relax[1]: 1e+300 / kappa = inf tau_w"),
    ("kappa = 1e-300\n[slide_hold_slide]\nV_hat = 1\nhold_times = [1]\n"
     "reslide_duration_relax = 1e300\n", "slide_hold_slide.reslide_duration_relax"),
    # a total time of inf tau_w: accepted
    ("kappa = 1\n[[segment]]\nkind = 'hold'\nduration = 1e308\n[[segment]]\nkind = 'hold'\n"
     "duration = 1e308\n", "total time overflows"),
])
def test_fuzzed_protocols_are_config_errors(text, needle):
    with pytest.raises(sb.ConfigError) as exc:
        loads_protocol(text, "fuzzed.toml")
    msg = str(exc.value)
    assert msg.startswith("fuzzed.toml: ") and needle in msg, msg


def test_byte_order_mark_is_accepted(tmp_path):
    f = tmp_path / "bom.toml"
    f.write_bytes(GOOD.encode("utf-8-sig"))
    assert load_protocol(f).kappa == 1e-3
