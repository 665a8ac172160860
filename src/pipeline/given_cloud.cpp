// What surface mode measures of a cloud whose normals are given (given_cloud.h).
//
// A cloud without normals is measured by its normal estimate (normals_for_visibility): the
// thickness of its surface, a spacing per point, and where it is noisy its points moved onto the
// surface and each point's answer its neighbours' majority. A cloud with normals had none of that,
// so noise hid its front layer behind itself: with the dragon's exact face normals and noise of
// 0.5 % of its diagonal (bench/accuracy's dragon-noise-0.005) surface mode scored mean F1 0.8894
// (recall 0.84), below the same points without normals (0.8989). Where a sample finds the points
// lying off their normals' tangent planes by more than kNoisyTangentOffset spacings (median), the
// estimate runs, and where its surface fit applies (noise wider than its neighbourhoods average
// out: CloudNormals::positions) the cloud is measured as one without normals is, while back-point
// removal keeps the given normals: dragon-noise-0.005 0.8894 -> 0.9160 (worst view 0.8277 ->
// 0.8917; docs/accuracy.md, "Noisy clouds with normals on 2026-12-24"). Below the fit's reach the
// estimate is not kept: on a ball on a floor seen 10 degrees above it, with noise of 1.5 and 2
// spacings, its measures cost 0.015 and 0.019 of F1, with 3 and 4 they gained 0.17 and 0.28
// (given_cloud_test.cpp). So there only the estimate's sample is made, which is what finds the fit
// out of reach (detail::estimate_noisy_cloud_normals): the whole estimate, made and dropped, had
// `pointvis visible` on 10^6 dragon points with normals and noise of 0.1 % of the diagonal take
// 3.25 s, the sample alone 0.45 s (0.09 s for the clean cloud; medians of 3, the masks the same).
// The clean cases gained a little when measured so (+0.0009 to +0.0067, cow-100k -0.0019), but
// the estimate costs 1.3-1.8 s per 10^6 points of a clean cloud (the normals step of `pointvis
// visible` without normals; with the fit and 0.5 % noise the whole command took 4.7-5.6 s)
// against 0.05 s for a whole view, so a clean cloud pays only the sample, which the uneven
// density's test makes anyway (one pass, sample_surface).
#include "pipeline/given_cloud.h"

#include "normals/normal_field.h"
#include "pipeline/uneven_spacing.h"
#include "visibility/density_spread.h"

namespace pointvis::detail {
namespace {

// The tangent offset (in spacings) above which a cloud with normals counts as noisy. Measured
// (sample_surface) on the accuracy cases with normals: at most 0.05 on the clean ones, 0.38 and
// 0.52 on the dragon with noise of 0.1 % and 0.5 % of its diagonal; on the bundled meshes'
// vertices with their vertex normals 0.04-0.20 (cow.ply's 2,903, whose spacing is a fair part of
// its curves' radii).
constexpr double kNoisyTangentOffset = 0.3;

}  // namespace

GivenCloudMeasures measure_given_cloud(std::span<const Vec3f> positions, std::span<const Vec3f> normals, double spacing,
                                       const VisibilityNormalsSettings& estimate, bool follow_density,
                                       bool follow_noise, int threads, const NormalProgress& progress,
                                       const NormalProgress& spacings_progress) {
  GivenCloudMeasures m;
  if (!follow_density && !follow_noise) return m;
  const SampledSurface sampled =
      sample_surface(positions, follow_noise ? normals : std::span<const Vec3f>{}, spacing, threads, follow_density);
  m.sparse_area = sampled.sparse_area;
  m.tangent_offset = sampled.tangent_offset;
  if (follow_noise && sampled.tangent_offset > kNoisyTangentOffset) {
    CloudNormals measured = estimate_noisy_cloud_normals(positions, estimate, progress);
    if (!measured.positions.empty()) {
      m.noisy = std::make_shared<const CloudNormals>(std::move(measured));
      return m;
    }
  }
  if (follow_density && density_is_uneven(sampled.sparse_area)) {
    if (spacings_progress) spacings_progress(0, positions.size());
    m.spacings = own_spacings(positions, spacing, estimate.estimate.k, threads);
    if (spacings_progress) spacings_progress(positions.size(), positions.size());
  }
  return m;
}

}  // namespace pointvis::detail
