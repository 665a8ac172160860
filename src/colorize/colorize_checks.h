// Internal: the settings check colorize.cpp and the pipelines over views share.
#pragma once

#include "pointvis/colorize.h"

namespace pointvis {

/// Throws Error(bad_argument) for an occlusion margin outside [0, 64] or a border below 0.5 pixel.
void check_colorize_settings(const ColorizeSettings& settings);

}  // namespace pointvis
