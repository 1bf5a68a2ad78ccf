// The table of range-pass kinds, and the choice among them.
#include "host/reconstruct/range_pass.h"

#include "common/atomic_file.h"

namespace er {

// One per file (grid_range_pass.cpp, line_laser_range_pass.cpp).
const RangePassKind& GridRangePass();
const RangePassKind& LineLaserRangePass();

namespace {

using KindFn = const RangePassKind& (*)();
constexpr KindFn kKinds[] = {
    &GridRangePass,
    &LineLaserRangePass,
};

}  // namespace

const RangePassKind& RangePassKindOf(const Dataset& d) {
  const std::vector<const FrameTag*> frames = d.Frames(Pass::kRange);
  if (frames.empty()) throw Error(d.dir + ": no range frames in the capture", Code::kNotFound);
  const RangePassKind* kind = nullptr;
  for (KindFn k : kKinds)
    if (k().Reads(frames[0]->pixel_format)) kind = &k();
  if (!kind)
    throw Error(d.dir + ": range frames of format \"" + frames[0]->pixel_format +
                    "\" (seq " + std::to_string(frames[0]->seq) + "): no reconstruction reads it",
                Code::kUnsupported);
  for (const FrameTag* t : frames)
    if (!kind->Reads(t->pixel_format))
      throw Error(d.dir + ": range frame seq " + std::to_string(t->seq) + " is \"" +
                      t->pixel_format + "\" but the pass began as " + kind->Name() +
                      " frames; one range pass has one shape",
                  Code::kInvalidArgument);
  return *kind;
}

void WriteRangePassOutput(const std::string& out_dir, const RangePassOutput& o) {
  ThrowIfError(MakeDirs(out_dir));
  ThrowIfError(WriteFileAtomic(out_dir + "/registration.json", o.registration.dump(2) + "\n"));
  ThrowIfError(WriteMeshPly(out_dir + "/mesh.ply", o.result.mesh));
  ThrowIfError(WriteFileAtomic(out_dir + "/reconstruct.json", o.report.dump(2) + "\n"));
}

}  // namespace er
