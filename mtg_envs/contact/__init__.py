"""Foot-ground contact written once: the smooth sphere-half-space law (:mod:`.law`), the
spheres and parameters the MJCF declares and their CasADi contact function
(:mod:`.spheres`), and its application in MuJoCo (:mod:`.actuation`)."""

from .actuation import FRAME_SITE, ContactActuation, actuator_names, contact_actuators_mjcf
from .law import ContactParameters, friction_force, normal_force, sphere_force
from .spheres import (ContactSpheres, contact_function, has_smooth_contact, read_spheres,
                      SPHERES_TEXT, PARAM_PREFIX)

__all__ = ["ContactActuation", "ContactParameters", "ContactSpheres", "FRAME_SITE",
           "PARAM_PREFIX", "SPHERES_TEXT", "actuator_names", "contact_actuators_mjcf",
           "contact_function", "friction_force", "has_smooth_contact", "normal_force",
           "read_spheres", "sphere_force"]
