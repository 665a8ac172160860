// The whole public API.
#pragma once

#include "pointvis/camera.h"
#include "pointvis/colmap.h"
#include "pointvis/colorize.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/normals.h"
#include "pointvis/point_cloud.h"
#include "pointvis/point_stream.h"
#include "pointvis/render.h"
#include "pointvis/scan_io.h"
#include "pointvis/sample.h"
#include "pointvis/stream.h"
#include "pointvis/vec.h"
#include "pointvis/visibility.h"
