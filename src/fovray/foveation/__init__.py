"""The math of foveation, in one place: the log-polar map (classic and annular), the foveal inset,
the ray budget and texel shape, the reconstruction filters, the barrel lens, the acuity (MAR) model.

Every mapping has a numpy version (for tests, analysis and the planners) and a Warp function of
the same name with a `wp_` prefix, used by the kernels; tests check that the two agree.
"""

from .acuity import (MAR_OMEGA0_DEG, MAR_SLOPE, AcuityFit, fit_alpha_for_buffer, fit_alpha_to_acuity,  # noqa: F401
                     mar_deg, sampling_violation)
from .budget import (SHAPES, BufferChoice, eye_layout, isotropic_aspect, solve_buffer, texel_aspect,  # noqa: F401
                     traced_rays)
from .filters import (FILTER_BILINEAR, FILTER_CATMULL_ROM, FILTER_GAUSSIAN, FILTERS, GAUSSIAN_SIGMA, TAP_OFFSETS,  # noqa: F401,E501
                      filter_id, filter_weights, sample_filtered, wp_filter_weights)
from .inset import (INSET_MARGIN, INSET_MIN_RADIUS, OVERLAP_PX, annulus_capacity, annulus_radius,  # noqa: F401
                    inset_capacity, inset_first_column, inset_radius, inset_side)
from .lens import LENS_PRESETS, lens_coefficients, lens_panel, lens_source, wp_lens_panel, wp_lens_source  # noqa: F401
from .logpolar import (TWO_PI, buffer_size, buffer_to_display, check_alpha, check_gaze, check_ratio,  # noqa: F401
                       display_to_buffer, log_max_radius, texel_spacing, wp_annulus_spacing, wp_annulus_to_display,
                       wp_display_to_annulus)
