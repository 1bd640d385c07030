// The binding stage of a scene: every vertex of the scene's region bound to the control surface, with
// the openings' chords as barriers for the candidate search, and the result as a report and a
// coloured mesh.
#pragma once

#include <optional>
#include <string>

#include "app/scene_surface.h"
#include "geometry/binding.h"
#include "geometry/medial_surface.h"

namespace facewarp {

struct SceneBinding {
  Binding binding;
  double seconds = 0.0;  // wall time of bind()
};

// Per mesh vertex: in the scene's region (every vertex when the scene names none).
std::vector<bool> region_mask(const Scene& scene, size_t vertex_count);
// A region vertex the mesh does not have, named; nullopt when every one is the mesh's.
std::optional<Error> region_error(const Scene& scene, size_t vertex_count);
// The mesh vertices inside the scene's mask loop: on a mesh piece that a mask marker lies on (not a
// mouth interior or an eye behind the openings), projected inside its polygon in the domain and on the
// face's side of the head (the back of the head projects onto the face too); empty without a mask
// boundary. The default region of a new face.
std::vector<int> vertices_inside_mask(const Scene& scene, const Mesh& mesh, const SceneTopology& topology);
// An opening's chord in the domain, between its leftmost and rightmost marker (the mouth or eye
// corners): it separates the upper from the lower lip or lid.
std::array<glm::dvec2, 2> opening_chord(const Scene& scene, const SceneTopology& topology, const BoundarySpec& opening);

BindInput scene_bind_input(const Scene& scene, const Mesh& mesh, const SceneTopology& topology);
// `previous` (with the surface it was made on): an earlier binding of the same mesh to reuse where
// the surface did not change (see BindInput).
Expected<SceneBinding> build_scene_binding(const Scene& scene, const Mesh& mesh, const SceneTopology& topology,
                                           const SceneSurface& surface, const BindOptions& options = {},
                                           const Binding* previous = nullptr,
                                           const ControlSurface* previous_surface = nullptr);

// JSON: counts per status, the singular, outside and folded elements, |h| statistics.
std::string binding_report_json(const SceneBinding& binding, const Mesh& mesh,
                                const std::vector<int>& beyond_medial_surface = {});
// The medial-surface approximation as a PLY point cloud: the finite poles on both sides, coloured by
// side (above S orange, below S blue), with their radius as a property.
std::string medial_surface_ply(const MedialSurface& medial);
// PLY with vertex colours: bound vertices by |h| (dark blue 0 → yellow at the largest), outside
// magenta, singular red, rigid grey; and the float properties `height` and `status`.
std::string binding_colored_ply(const Binding& binding, const Mesh& mesh);
// Those colours (RGB 0..255), one per mesh vertex.
std::vector<std::array<int, 3>> binding_colours(const Binding& binding);
// What those colours mean: (label, RGB 0..255), for pictures and the studio's legend.
std::vector<std::pair<std::string, std::array<int, 3>>> binding_legend(const Binding& binding);
// The same colours, seen from the front of the face (the projection's forward direction).
Expected<bool> save_binding_picture(const std::filesystem::path& path, const Binding& binding, const Mesh& mesh,
                                    const SceneTopology& topology);

}  // namespace facewarp
