#pragma once
// The turntable's axis from a board turning with the table (the rig sweep), and cam_from_table.
// Direction: the mean axis of the board's turns between stops (table_axis.cpp says why not the
// corner circles' plane normal). Position: each board corner traces a circle about the axis; one
// centre shared by all circles (in the plane across the axis) is where the axis passes.
//
// The table frame (common/geometry.h): z along the axis, up; table angles grow counter-clockwise
// about +z seen from above. So the sign of z comes from the commanded angles: the direction in
// which the corners turn as the angle grows. The board must stand upright (its printed top up):
// if the axis the angles give points down the board, the table turns clockwise as its angle
// grows, which no table frame can express, and the fit refuses with that message.
// x: the board's x axis at commanded angle 0 (first sweep), turned into the table's plane;
// y = z x x. Origin: on the axis, table_offset_mm below the first sweep's lowest row of inner
// corners (BoardSpec::table_offset_mm), so it sits on the table surface.
#include <vector>

#include <nlohmann/json.hpp>

#include "common/board_spec.h"
#include "common/geometry.h"

namespace er {

struct SweepStop {
  int sweep = 0;                  // board placements (tilts): tracks are per sweep and corner
  double angle_deg = 0;           // the table's commanded (or tagged) angle
  Pose3 cam_from_board = Pose3::Identity();
};

struct TableAxisFit {
  Vec3 axis_cam = Vec3::UnitZ();  // unit, up, camera frame
  Pose3 cam_from_table = Pose3::Identity();
  double plane_rms_mm = 0;        // corners off their circle's plane (across the axis)
  double circle_rms_mm = 0;       // corners off their circle about the axis (in the plane)
  double angle_rms_deg = 0;       // turned angle against the commanded one (after one offset)
  int tracks = 0;                 // corner circles used
  nlohmann::json ToJson() const;
};

// Throws er::Error when the stops cannot determine the axis (fewer than 3 stops per sweep, an
// angle span under 10 degrees) or the table turns clockwise as its angle grows.
TableAxisFit FitTableAxis(const std::vector<SweepStop>& stops, const BoardSpec& b);

}  // namespace er
