"""MJCF of the ``mtg_envs.mtg`` plugin: its config attributes, and MTG actuators written
from a parameter table (the table stays the one source of the numbers).

One MTG is one plugin actuator plus its damper::

    <extension><plugin plugin="mtg_envs.mtg"/></extension>
    <actuator>
      <plugin name="knee_flexor" plugin="mtg_envs.mtg" joint="knee" ctrlrange="0 1"
              actdim="1">            <!-- actdim 0: activation = ctrl -->
        <config key="direction" value="flexor"/>     <!-- or extensor -->
        <config key="tau0" value="160"/> ... (ATTRIBUTES)
      </plugin>
      <general name="knee_flexor_damper" joint="knee" gaintype="affine" gainprm="0 0 -1"
               ctrllimited="false"/>
    </actuator>

``ctrl`` of the plugin actuator is the excitation (or activation) in [0, 1]; the damper's
``ctrl`` is written by the plugin (the MTG's velocity slope, see ``mtg_plugin.c``). Joint
damping (eqs. 5, 7) stays MuJoCo's ``dof_damping`` (the joint's ``damping`` attribute).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET

from ..mtg import MTGOptions, MTGSet
from .build import CONTACT_PLUGIN_NAME, PLUGIN_NAME

#: Numeric config attributes and what they are (required unless a default exists in
#: :class:`~mtg_envs.mtg.MTGParams` / :class:`~mtg_envs.mtg.MTGSet`; ``l0`` absent: no
#: passive element).
NUMERIC = {
    "tau0": "maximum isometric torque, N m",
    "qdot_max": "maximum shortening velocity, rad/s",
    "h": "fA vertex angle, rad (flexion)",
    "k": "fA vertex value",
    "p": "fA concavity, rad^2, < 0",
    "l0": "passive slack angle, rad (absent: no passive element)",
    "kpe": "passive shape factor",
    "eps0": "passive strain, rad",
    "beta_pe": "passive damping",
    "tau_act": "activation time constant, s",
    "tau_deact": "deactivation time constant, s",
}
#: Every config attribute the MTG plugin accepts (MuJoCo refuses others).
ATTRIBUTES = ("direction", "flexion_sign", *NUMERIC, "smooth_fv", "damper")



def _num(x: float) -> str:
    return repr(float(x))


def mtg_actuators(mtgs: MTGSet, *, activation_dynamics: bool = False,
                  options: MTGOptions = MTGOptions(), implicit: bool = True) -> list:
    """The plugin actuators of ``mtgs`` (``<joint>_flexor``, ``<joint>_extensor``) and,
    with ``implicit``, their dampers (``<name>_damper``), as ElementTree elements."""
    elements = []
    for joint in mtgs.joints:
        for kind, m in (("flexor", joint.flexor), ("extensor", joint.extensor)):
            name = f"{joint.joint}_{kind}"
            attrs = {"name": name, "plugin": PLUGIN_NAME, "joint": joint.joint,
                     "ctrlrange": "0 1"}
            if activation_dynamics:
                # no actrange (MuJoCo allows it only with a dyntype): with the ctrl in
                # [0, 1] and h < tau_act the Euler step is a convex combination of the
                # activation and the excitation, so the activation stays in [0, 1]
                attrs["actdim"] = "1"
            el = ET.Element("plugin", attrs)
            config = {"direction": kind, "flexion_sign": str(joint.flexion_sign),
                      "tau0": _num(m.tau0), "qdot_max": _num(m.qdot_max), "h": _num(m.h),
                      "k": _num(m.k), "p": _num(m.p)}
            if options.passive and m.l0 is not None:
                config.update(l0=_num(m.l0), kpe=_num(m.kpe), eps0=_num(m.eps0),
                              beta_pe=_num(m.beta_pe))
            if activation_dynamics:
                config.update(tau_act=_num(mtgs.tau_act), tau_deact=_num(mtgs.tau_deact))
            if options.smooth_fv:
                config["smooth_fv"] = "true"
            if not implicit:
                config["damper"] = "none"
            for key, value in config.items():
                ET.SubElement(el, "config", key=key, value=value)
            elements.append(el)
            if implicit:
                elements.append(ET.Element("general", {
                    "name": f"{name}_damper", "joint": joint.joint, "gaintype": "affine",
                    "gainprm": "0 0 -1", "ctrllimited": "false"}))
    return elements


def plugin_xml(xml_file: str, mtgs: MTGSet | None = None, *, contact: bool = False,
               **kwargs) -> tuple[str, dict]:
    """An MJCF rewritten with the plugins' actuators in place of the Python-driven ones.

    With ``mtgs``: the MTG motors ``<joint>_flexor``/``_extensor`` and the dampers
    ``<joint>_mtg_damper`` (as :class:`~mtg_envs.actuation.MTGActuation` drives them)
    become :func:`mtg_actuators` (``kwargs`` go there). With ``contact``: an instance of
    the ``mtg_envs.contact`` plugin drives the contact spheres' actuators (the ones
    :class:`~mtg_envs.contact.ContactActuation` drives from Python; ``contact_plugin.c``).

    Returns ``(xml, assets)``: the new top-level MJCF text and the files it includes
    (name -> bytes), for ``mujoco.MjModel.from_xml_string(xml, assets)``.
    """
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    root = ET.parse(xml_file, parser).getroot()
    new_mtgs = mtg_actuators(mtgs, **kwargs) if mtgs is not None else []
    replaced = set()
    if mtgs is not None:
        replaced = set(mtgs.mtg_names) | {f"{j}_mtg_damper" for j in mtgs.joint_names}
    found = set()
    for actuator in root.iter("actuator"):
        children = list(actuator)
        for c in children:
            actuator.remove(c)
        for c in children:
            name = c.get("name")
            if name in replaced:
                if not found & replaced:  # the MTGs go where the first MTG motor was
                    for el in new_mtgs:
                        actuator.append(el)
                found.add(name)
            else:
                actuator.append(c)
    missing = (set(mtgs.mtg_names) if mtgs is not None else set()) - found
    if missing:
        raise ValueError(f"{xml_file} has no MTG motors {sorted(missing)}: an MTG MJCF "
                         "drives each joint of the table by '<joint>_flexor' and "
                         "'<joint>_extensor'")
    extension = ET.Element("extension")
    if mtgs is not None:
        ET.SubElement(extension, "plugin", plugin=PLUGIN_NAME)
    if contact:
        ET.SubElement(ET.SubElement(extension, "plugin", plugin=CONTACT_PLUGIN_NAME),
                      "instance", name="smooth_contact")
    root.insert(next((i + 1 for i, c in enumerate(root) if c.tag == "include"), 0), extension)
    ET.indent(root, "  ")
    return ET.tostring(root, encoding="unicode"), _included(xml_file)


def _included(xml_file: str) -> dict:
    """The files ``xml_file`` includes, recursively, by the names it gives them."""
    folder, assets, todo = os.path.dirname(os.path.abspath(xml_file)), {}, [xml_file]
    while todo:
        for inc in ET.parse(todo.pop()).getroot().iter("include"):
            name = inc.get("file")
            if name and name not in assets:
                path = os.path.join(folder, name)
                with open(path, "rb") as f:
                    assets[name] = f.read()
                todo.append(path)
    return assets


#: The committed example (``assets/pendulum_mtg_plugin.xml``) and what it says of itself.
EXAMPLE = "pendulum_mtg_plugin.xml"
_EXAMPLE_HEADER = """ The thesis' MTG pendulum with the mtg_envs.mtg MuJoCo actuator plugin: one
     flexor/extensor pair (Table 1's parameters, from mtg_envs/mtg/tables/pendulum.json),
     excitations in [0, 1] as ctrl, activations (actdim 1) as act. Generated by
     mtg_envs.plugin.mjcf.example_xml() from pendulum_mtg.xml; do not edit by hand.
     Build the plugin once (`mtg-envs plugin`), then: python -m mujoco.viewer --mjcf=THIS_FILE
     (`import mujoco` registers it through the mujoco.plugins entry point). """


def example_xml() -> str:
    """The text of the committed plugin example, generated from the pendulum's table."""
    from ..assets_path import asset_path
    from ..mtg import PENDULUM

    xml, _ = plugin_xml(asset_path("pendulum_mtg.xml"), PENDULUM, activation_dynamics=True)
    return f"<!--{_EXAMPLE_HEADER}-->\n{xml}\n"
