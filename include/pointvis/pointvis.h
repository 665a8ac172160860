// The whole public API.
#pragma once

#include "pointvis/camera.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/point_cloud.h"
#include "pointvis/render.h"
#include "pointvis/sample.h"
#include "pointvis/vec.h"
#include "pointvis/visibility.h"
