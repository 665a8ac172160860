// The whole public API.
#pragma once

#include "pointvis/camera.h"
#include "pointvis/colmap.h"
#include "pointvis/colorize.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/files.h"
#include "pointvis/io.h"
#include "pointvis/normals.h"
#include "pointvis/pipeline.h"
#include "pointvis/point_cloud.h"
#include "pointvis/render.h"
#include "pointvis/report.h"
#include "pointvis/scan_io.h"
#include "pointvis/sample.h"
#include "pointvis/vec.h"
#include "pointvis/visibility.h"
