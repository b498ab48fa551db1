"""The plugin registry: duplicates, unknown names, failing plugins, check_pending, autoload."""
from __future__ import annotations

import types

import numpy as np
import pluggy
import pytest

import arbiter_core as ac
import arbiter_core.discovery as discovery
import arbiter_core.registry as registry_mod
from arbiter_core import hookimpl
from arbiter_core.executor import Executor
from arbiter_core.errors import DuplicateComponentError, PluginError, UnknownComponentError
from arbiter_core.registry import (DISTRIBUTION, build_registry, make_plugin_manager,
                                   registry_from_plugins)
from arbiter_idiotypic import IdiotypicArbiter


class ConstantArbiter(ac.Arbiter):
    """Always runs alpha."""

    name = "constant"

    def choose(self, network, match, rng=None):
        return ac.Selection(match.alpha, match.alpha)


class OtherConstant(ConstantArbiter):
    """Same name, different plugin."""


def plugin(name, **hooks):
    """A plugin module called ``name`` with the given hook functions (marked hookimpl)."""
    mod = types.ModuleType(name)
    for hook_name, fn in hooks.items():
        setattr(mod, hook_name, hookimpl(fn))
    return mod


def registering(name, *classes, kind="arbiter"):
    def arbiter_register(register):
        for cls in classes:
            getattr(register, f"add_{kind}")(cls)
    return plugin(name, arbiter_register=arbiter_register)


# -- building --------------------------------------------------------------------------------------

def test_registry_from_plugins_records_the_providing_plugin():
    reg = registry_from_plugins([registering("alpha_plugin", ConstantArbiter)])
    entry = reg.entry("arbiter", "constant")
    assert entry.obj is ConstantArbiter and entry.plugin == "alpha_plugin"
    assert entry.description == "Always runs alpha."
    assert reg.names("arbiter") == ["constant"]
    assert ("arbiter", "constant", "alpha_plugin", "Always runs alpha.") in reg.as_table()
    assert isinstance(reg.create("arbiter", "constant"), ConstantArbiter)


def test_make_plugin_manager_and_build_registry_with_a_class_plugin():
    class ClassPlugin:
        @staticmethod
        @hookimpl
        def arbiter_register(register):
            register.add_arbiter(ConstantArbiter)

    pm = make_plugin_manager()
    pm.register(ClassPlugin, name="class_plugin")
    reg = build_registry(pm)
    assert reg.entry("arbiter", "constant").plugin == "class_plugin"
    assert reg.plugin_manager is pm


def test_every_add_method():
    from arbiter_core.testing import FakeWorld, ScriptedReinforcer

    class S(ac.Sensor):
        name = "s"

        def read(self, world):
            return 0

    class D(ac.AntigenDetector):
        name = "d"
        antigens = ("a",)
        priorities = (0,)

        def detect(self, readings):
            return ac.Presentation({0}, 0)

    class A(ac.Antibody):
        name = "a"

        def command(self, readings):
            return (0.0, 0.0)

    class E(Executor):
        name = "e"

        def map_unordered(self, fn, tasks, keys=None):
            return map(fn, tasks)

    def arbiter_register(register):
        register.add_arbiter(ConstantArbiter)
        register.add_sensor(S)
        register.add_detector(D)
        register.add_antibody(A)
        register.add_reinforcer(ScriptedReinforcer)
        register.add_executor(E)
        register.add_robot(ac.RobotSpec("r", ("s",), "d", ("a",), "scripted"))
        register.add_world("w", FakeWorld, "a round room")
        register.add_world_format(".ROUND", lambda path, **o: FakeWorld(), "round files")

    reg = registry_from_plugins([plugin("all_kinds", arbiter_register=arbiter_register)])
    assert {k: reg.names(k) for k in registry_mod.KINDS} == {
        "arbiter": ["constant"], "antibody": ["a"], "detector": ["d"], "sensor": ["s"],
        "reinforcer": ["scripted"], "robot": ["r"], "world": ["w"], "world_format": [".round"],
        "executor": ["e"]}
    assert isinstance(reg.open_world("w", radius=2.0), FakeWorld)
    with pytest.raises(ac.ArbiterInputError, match="not found"):
        reg.open_world("missing.round")


@pytest.mark.parametrize("call,arg", [
    ("add_arbiter", IdiotypicArbiter.__init__), ("add_arbiter", ac.Sensor), ("add_sensor", ConstantArbiter),
    ("add_robot", "pioneer"), ("add_arbiter", ac.Arbiter)])
def test_wrong_things_added_name_the_plugin(call, arg):
    def arbiter_register(register):
        getattr(register, call)(arg)
    with pytest.raises(PluginError, match="'sloppy'"):
        registry_from_plugins([plugin("sloppy", arbiter_register=arbiter_register)])


def test_component_without_a_name():
    class Nameless(ConstantArbiter):
        name = ""
    with pytest.raises(PluginError, match="'nameless_plugin'.*without a name"):
        registry_from_plugins([registering("nameless_plugin", Nameless)])


# -- duplicates ------------------------------------------------------------------------------------

def test_duplicate_component_names_both_plugins():
    with pytest.raises(DuplicateComponentError) as info:
        registry_from_plugins([registering("first_plugin", ConstantArbiter),
                               registering("second_plugin", OtherConstant)])
    message = str(info.value)
    assert "'constant'" in message and "arbiter" in message
    assert "'first_plugin'" in message and "'second_plugin'" in message


def test_duplicate_against_a_builtin_names_both():
    import arbiter_idiotypic.plugin as builtin

    class Impostor(ConstantArbiter):
        name = "idiotypic"

    with pytest.raises(DuplicateComponentError) as info:
        registry_from_plugins([builtin, registering("impostor_plugin", Impostor)])
    assert "'arbiter_idiotypic.plugin'" in str(info.value) and "'impostor_plugin'" in str(info.value)


def test_same_name_in_different_kinds_is_fine():
    class SensorConstant(ac.Sensor):
        name = "constant"

        def read(self, world):
            return 1.0

    reg = registry_from_plugins([registering("a_plugin", ConstantArbiter),
                                 registering("b_plugin", SensorConstant, kind="sensor")])
    assert reg.get("sensor", "constant") is SensorConstant


# -- unknown names ---------------------------------------------------------------------------------

def test_unknown_name_message_exactly():
    import arbiter_idiotypic.plugin as builtin
    reg = registry_from_plugins([builtin, registering("c_plugin", ConstantArbiter)])
    with pytest.raises(UnknownComponentError) as info:
        reg.create("arbiter", "idiotipic")
    assert str(info.value) == "unknown arbiter 'idiotipic'; did you mean 'idiotypic'? available: constant, idiotypic"
    assert isinstance(info.value, ValueError)


def test_unknown_name_without_a_close_match_and_empty_kind():
    reg = registry_from_plugins([registering("c_plugin", ConstantArbiter)])
    assert str(pytest.raises(UnknownComponentError, reg.get, "arbiter", "zzz").value) == \
        "unknown arbiter 'zzz'; available: constant"
    assert str(pytest.raises(UnknownComponentError, reg.get, "sensor", "laser").value) == \
        "unknown sensor 'laser'; available: none"


def test_unknown_kind():
    reg = registry_from_plugins([])
    with pytest.raises(ac.ArbiterInputError, match="unknown component kind 'arbitre'"):
        reg.get("arbitre", "idiotypic")


def test_global_create_arbiter_unknown_name():
    with pytest.raises(UnknownComponentError, match=r"^unknown arbiter 'idiotipic'; did you mean 'idiotypic'\? available: "):
        ac.create_arbiter("idiotipic")


def test_unknown_world():
    reg = registry_from_plugins([])
    with pytest.raises(ac.ArbiterInputError, match="unknown world 'M9'"):
        reg.open_world("M9")


# -- failing and misspelt plugins ------------------------------------------------------------------

def test_a_plugin_whose_hook_raises_is_reported_by_name():
    def arbiter_register(register):
        raise RuntimeError("boom")
    with pytest.raises(PluginError) as info:
        registry_from_plugins([registering("fine_plugin", ConstantArbiter),
                               plugin("broken_plugin", arbiter_register=arbiter_register)])
    message = str(info.value)
    assert "'broken_plugin'" in message and "arbiter_register" in message and "boom" in message
    assert "fine_plugin" not in message
    assert isinstance(info.value.__cause__, RuntimeError)


def test_misspelt_hook_fails_loudly_via_check_pending():
    typo = plugin("typo_plugin", arbiter_registr=lambda register: None)
    pm = make_plugin_manager()
    pm.register(typo, name="typo_plugin")
    with pytest.raises(pluggy.PluginValidationError):
        pm.check_pending()
    with pytest.raises(PluginError, match="'typo_plugin'.*arbiter_registr"):
        build_registry(pm)
    with pytest.raises(PluginError, match="typo_plugin"):
        registry_from_plugins([typo])


def test_hook_with_an_unknown_argument_fails_at_registration():
    bad = plugin("argument_plugin", arbiter_register=lambda registry: None)  # `register`, not `registry`
    with pytest.raises(PluginError, match="'argument_plugin'"):
        registry_from_plugins([bad])


def test_unmarked_functions_are_ignored():
    mod = types.ModuleType("unmarked_plugin")
    mod.arbiter_registr = lambda register: None  # not a hookimpl: not a hook at all
    mod.helper = lambda: None
    assert registry_from_plugins([mod]).names("arbiter") == []


# -- entry points and autoload (the real installed distribution is in test_core_entrypoint.py) -----

class FakeDist:
    def __init__(self, name):
        self.name = name


class FakeEntryPoint:
    def __init__(self, name, dist, target, *, fails=False):
        self.name, self.dist, self._target, self._fails = name, FakeDist(dist), target, fails

    def load(self):
        if self._fails:
            raise ImportError("No module named 'missing_dep'")
        return self._target


@pytest.fixture
def fake_entry_points(monkeypatch):
    import arbiter_idiotypic.plugin as builtin
    eps = [FakeEntryPoint("third", "someone-elses-plugin", registering("third_module", ConstantArbiter)),
           FakeEntryPoint("idiotypic", DISTRIBUTION, builtin)]

    def entry_points(group):
        assert group == "arbiter"
        return list(eps)

    monkeypatch.setattr(discovery, "metadata", types.SimpleNamespace(entry_points=entry_points))
    return eps


def names_loaded():
    pm = make_plugin_manager()
    discovery.load_entry_point_plugins(pm)
    reg = build_registry(pm)
    return reg.names("arbiter"), {n for n, _ in pm.list_name_plugin()}


def test_entry_points_load_third_party_plugins(fake_entry_points, monkeypatch):
    monkeypatch.delenv("ARBITER_DISABLE_PLUGIN_AUTOLOAD", raising=False)
    assert names_loaded() == (["constant", "idiotypic"], {"third", "idiotypic"})
    monkeypatch.setenv("ARBITER_DISABLE_PLUGIN_AUTOLOAD", "0")
    assert names_loaded()[0] == ["constant", "idiotypic"]


@pytest.mark.parametrize("value", ["1", "yes", "true"])
def test_disable_autoload_skips_third_party_plugins(fake_entry_points, monkeypatch, value):
    monkeypatch.setenv("ARBITER_DISABLE_PLUGIN_AUTOLOAD", value)
    assert names_loaded() == (["idiotypic"], {"idiotypic"})


def test_explicit_autoload_argument_wins(fake_entry_points, monkeypatch):
    monkeypatch.setenv("ARBITER_DISABLE_PLUGIN_AUTOLOAD", "1")
    pm = make_plugin_manager()
    discovery.load_entry_point_plugins(pm, autoload=True)
    assert build_registry(pm).names("arbiter") == ["constant", "idiotypic"]


def test_entry_point_that_fails_to_import_is_reported_by_name(fake_entry_points, monkeypatch):
    monkeypatch.delenv("ARBITER_DISABLE_PLUGIN_AUTOLOAD", raising=False)
    fake_entry_points.append(FakeEntryPoint("shaky", "shaky-dist", None, fails=True))
    with pytest.raises(PluginError, match=r"plugin 'shaky' \(from shaky-dist\) failed to load: ImportError"):
        names_loaded()
    # ... unless autoload is off, in which case it is never imported
    monkeypatch.setenv("ARBITER_DISABLE_PLUGIN_AUTOLOAD", "1")
    assert names_loaded()[0] == ["idiotypic"]


def test_entry_point_with_a_misspelt_hook_is_reported_by_name(fake_entry_points, monkeypatch):
    monkeypatch.delenv("ARBITER_DISABLE_PLUGIN_AUTOLOAD", raising=False)
    fake_entry_points.append(FakeEntryPoint("typo", "typo-dist", plugin("typo_mod", arbiter_registr=lambda register: None)))
    with pytest.raises(PluginError, match="'typo'"):
        names_loaded()


def test_third_party_entry_point_sharing_a_builtin_name_is_not_silently_dropped(fake_entry_points, monkeypatch):
    monkeypatch.delenv("ARBITER_DISABLE_PLUGIN_AUTOLOAD", raising=False)
    softmax = type("Softmax", (ConstantArbiter,), {"name": "softmax"})
    fake_entry_points.insert(0, FakeEntryPoint("idiotypic", "someone-elses-plugin",
                                               registering("softmax_module", softmax)))
    try:
        names = names_loaded()[0]
    except (PluginError, DuplicateComponentError) as exc:
        assert "someone-elses-plugin" in str(exc) and DISTRIBUTION in str(exc)
        return
    assert "softmax" in names and "idiotypic" in names


def test_get_registry_is_built_from_entry_points_and_can_be_replaced():
    original = ac.get_registry()
    assert "idiotypic" in original.names("arbiter")
    assert original.entry("arbiter", "idiotypic").plugin == "idiotypic"  # the entry point's name
    mine = registry_from_plugins([registering("mine", ConstantArbiter)])
    try:
        ac.set_registry(mine)
        assert ac.get_registry() is mine
        assert isinstance(ac.create_arbiter("constant"), ConstantArbiter)
        assert isinstance(ac.create("arbiter", "constant"), ConstantArbiter)
    finally:
        ac.set_registry(original)
    assert ac.get_registry() is original


def test_an_entry_point_that_fails_half_way_leaves_nothing_behind(fake_entry_points, monkeypatch):
    monkeypatch.delenv("ARBITER_DISABLE_PLUGIN_AUTOLOAD", raising=False)

    def arbiter_register(register):
        register.add_arbiter(OtherConstant)      # registered, then the hook fails
        raise RuntimeError("half-installed")

    fake_entry_points[0] = FakeEntryPoint("third", "someone-elses-plugin",
                                          plugin("third_module", arbiter_register=arbiter_register))
    pm = make_plugin_manager()
    loaded = discovery.load_entry_point_plugins(pm)
    with pytest.warns(UserWarning, match="plugin 'third' \\(from someone-elses-plugin\\) failed"):
        reg = build_registry(pm, tolerate=loaded)
    assert reg.names("arbiter") == ["idiotypic"]
    assert [(f.plugin, f.dist) for f in reg.failures] == [("third", "someone-elses-plugin")]
    assert "arbiter_register raised RuntimeError: half-installed" in reg.failures[0].error
    assert pm.get_plugin("third") is None             # unregistered: its observers do not run either
    with pytest.raises(UnknownComponentError, match="plugin 'third'.*may provide it"):
        reg.get("arbiter", "constant")


def test_an_executor_must_derive_from_the_executor_base():
    class NotAnExecutor:
        name = "nope"

    with pytest.raises(PluginError, match="'lazy_plugin': add_executor expects a subclass of Executor"):
        registry_from_plugins([registering("lazy_plugin", NotAnExecutor, kind="executor")])


def test_one_registry_cache_for_the_entry_points_and_for_extra_plugins():
    from arbiter_core.experiments import experiment_registry
    extra = registering("cached_extra_plugin", type("Cached", (ConstantArbiter,), {"name": "cached-constant"}))
    original = ac.get_registry()
    with_extra = ac.get_registry([extra])
    assert with_extra is ac.get_registry([extra]) and with_extra is not original
    assert "cached-constant" in with_extra.names("arbiter") and "cached-constant" not in original.names("arbiter")
    assert experiment_registry() is original
    try:
        ac.set_registry(None)                           # forgets every registry
        assert ac.get_registry([extra]) is not with_extra
    finally:
        ac.set_registry(original)
    assert ac.get_registry() is original


def test_the_registry_keeps_its_failures_to_itself():
    reg = registry_from_plugins([])
    assert reg.failures == ()
    with pytest.raises(AttributeError):
        reg.failures = []


@pytest.mark.parametrize("doc,shown", [
    ("One line.", "One line."),
    ("A sentence that runs\n    over two lines. And a second one.", "A sentence that runs over two lines."),
    ("Alpha by S1 (Eq. 6), e.g. 0.5 m/s; no stop", "Alpha by S1 (Eq. 6), e.g. 0.5 m/s; no stop"),
    ("First paragraph\nwithout a stop\n\nSecond paragraph.", "First paragraph without a stop"),
    (None, ""),
])
def test_a_description_is_the_docstrings_first_sentence(doc, shown):
    cls = type("Described", (ConstantArbiter,), {"name": "described", "__doc__": doc})
    reg = registry_from_plugins([registering("described_plugin", cls)])
    assert reg.entry("arbiter", "described").description == shown
