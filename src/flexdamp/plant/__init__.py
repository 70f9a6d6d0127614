"""Plant assembly: named coordinates, ``M, C, K, F``, state space, energy and motor-speed
matrices, named physical signals, sensors (:mod:`flexdamp.plant.sensors`: measured signals with white
noise), the 3-D assembly (with gyroscopic ``G``), modal initial conditions, rigid-body deflation,
modal reduction and export.

Layer 3 of the pipeline. May import: :mod:`flexdamp.structure`, :mod:`flexdamp.actuators`.
"""

from .assembly import Plant, assemble, check_placement, structural_damping_matrix
from .frequency import (disturbance_input, disturbance_matrix, frequency_grid, frequency_response, impulse_state,
                        natural_frequencies, static_response, white_noise_rms)
from .export import export_plant, read_export
from .pycontrol import to_nonlinear_iosystem, to_statespace
from .signals import available_signals, signal_rows
from .initial import modal_energies, modal_initial_state, parse_modes
from .reduction import ReducedPlant, modes_below, reduce_below, reduce_modes
from .rigid import deflate_rigid_body, rigid_body_modes
from .spatial import assemble_spatial, controllable_families, family_coordinates, planar_restriction

__all__ = ["Plant", "assemble", "check_placement", "structural_damping_matrix", "deflate_rigid_body", "rigid_body_modes", "export_plant",
           "read_export", "to_statespace", "to_nonlinear_iosystem", "available_signals", "signal_rows",
           "ReducedPlant", "reduce_modes", "reduce_below", "modes_below", "disturbance_input", "disturbance_matrix", "frequency_response",
           "white_noise_rms", "frequency_grid", "natural_frequencies", "static_response", "impulse_state",
           "modal_initial_state", "parse_modes", "modal_energies", "assemble_spatial", "controllable_families",
           "family_coordinates", "planar_restriction"]
