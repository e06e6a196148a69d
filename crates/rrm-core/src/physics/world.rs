//! The Rapier world: dynamic balls, the static mesh in several representations (its exact
//! triangles, and either cuts of rrm's BVH or simplified levels of the mesh), static planes, and
//! each step the per-body choice from the gaze.
//!
//! The switch is done with collision groups: every representation is one static collider in
//! its own group, and a ball's filter names the one it collides with. The narrow phase tests
//! groups before any geometry, so a pair filtered out costs a bit test; switching a body is one
//! write, with no collider added or removed (no broad-phase rebuild, other contacts' warm starts
//! kept).

use super::choice;
use super::coarse::{Origin, ProxyStats, Tree};
use super::proxy::Kind;
use super::simplified::{self, Level, LevelStats, Levels};
use super::{Config, Depth, Mode};
use crate::acuity::mar_deg;
use crate::bvh::BuildParams;
use crate::error::{check_finite, invalid, Result};
use crate::mesh::Mesh;
use crate::scene::{Camera, Projector, Scene};
use glam::{Mat3, Quat, Vec3};
use rapier3d::parry::query::PointQuery;
use rapier3d::parry::shape::{TriMesh, TriMeshFlags};
use rapier3d::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// Collision groups: balls, static planes, the exact mesh, then one per coarse representation.
const G_BALLS: u32 = 1 << 0;
const G_PLANES: u32 = 1 << 1;
const G_EXACT: u32 = 1 << 2;
const FIRST_COARSE_BIT: u32 = 3;
/// Coarse representations that fit in the 32 group bits left.
pub const MAX_COARSE: u32 = 32 - FIRST_COARSE_BIT;
/// How far Rapier lets contacts sink before it pushes them apart (m). Its default, 5 mm, would
/// show as balls sunk into the mesh; 1 mm is below a pixel at the scene's distance.
const ALLOWED_LINEAR_ERROR_M: f32 = 0.001;
/// Default contact skin of every static collider (m): resting contacts sink by up to the
/// allowed error, and a ball rolling at ~2 m/s over concave curvature by the sagitta of one
/// step's travel (about 1 mm measured on the bumpy test surface); 3 mm keeps both in the skin,
/// out of the true surface.
pub const DEFAULT_SKIN_M: f32 = 3.0 * ALLOWED_LINEAR_ERROR_M;
/// Default of how far ahead along its velocity a body's contacts are made (soft CCD, m): a
/// ball falling 2.4 m (the scene's highest) moves 0.12 m per step at 60 Hz.
pub const DEFAULT_SOFT_CCD_M: f32 = 0.15;
/// Angular damping of the balls (1/s): Rapier has no rolling resistance, so without it a ball
/// on the floor rolls until it leaves the floor's edge.
pub const ANGULAR_DAMPING: f32 = 1.0;
/// Half thickness of the box that stands for a static plane (m), below its surface.
const PLANE_HALF_THICKNESS_M: f32 = 0.05;
/// Display degrees per metre are measured over this length at a body (m).
const PROBE_LENGTH_M: f32 = 1e-3;
/// A body this close to a representation (m, beyond the skin) touches it.
const TOUCH_M: f32 = 0.001;
/// Eccentricity of a body behind the eye (degrees): the far periphery.
const BEHIND_DEG: f32 = 180.0;
/// A body's probe of the coarse stand-ins reaches this much farther than it needs (m), so it
/// stays valid until the body has moved this far: a resting body never probes again, one
/// rolling on the mesh every few steps. A fraction of the balls' radius, so it adds little to
/// the gaps seen. (Far from the mesh a probe reaches as far as it finds nothing.)
const PROBE_SLACK_M: f32 = 0.01;
/// The keep-out correction's passes per ball and step (a crease of two faces needs two, a
/// corner three) and the depth below which a ball counts as on the surface: a micrometre, the
/// f32 noise of the distance query at metre scale.
const KEEP_OUT_PASSES: usize = 4;
const KEEP_OUT_SLACK_M: f32 = 1e-6;

/// A dynamic ball to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct BallSpec {
    pub name: String,
    pub center: Vec3,
    pub radius: f32,
}

/// A static finite plane: `origin + a*u + b*v`, `|a| <= half_extent.0`, `|b| <= half_extent.1`,
/// solid on the side opposite its normal u x v.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneSpec {
    pub origin: Vec3,
    pub u: Vec3,
    pub v: Vec3,
    pub half_extent: (f32, f32),
}

struct Ball {
    name: String,
    body: RigidBodyHandle,
    collider: ColliderHandle,
    radius: f32,
    /// Current representation: 0 the coarsest, `Coarse::len()` the exact mesh.
    fine: u32,
    switches: u64,
    /// The last probe of the coarse stand-ins near it (depth "auto").
    probe: Option<Probed>,
    /// Where it last failed to coarsen (it overlapped the coarser proxies) and what it tried:
    /// from the same place, the same try fails the same way, so it is not made again.
    stuck: Option<(Vec3, u32, u32)>,
    /// Where it was last seen on the image, and from where; kept while it does not move (a
    /// resting ball) and the view does not change.
    seen: Option<(Vec3, Place)>,
}

/// Where a point is on the image: its pixel (None behind the eye) and the display degrees per
/// metre there.
type Place = (Option<(f32, f32)>, f32);

/// What a body's last probe found: valid wherever the body's reach stays inside `reach` of `at`.
struct Probed {
    at: Vec3,
    reach: f32,
    /// Per coarse representation, the largest gap plus the skin of its proxies in reach (m); 0:
    /// none in reach.
    gap: Vec<f32>,
}

impl Probed {
    /// No stand-in in reach.
    fn clear(&self) -> bool {
        self.gap.iter().all(|&g| g == 0.0)
    }
}

/// One body's state, for measuring (nothing here is needed to step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    pub center: Vec3,
    pub velocity: Vec3,
    /// Depth of the cut (or index of the simplified level, 0 the coarsest) it collides with;
    /// None for the exact mesh.
    pub depth: Option<u32>,
    pub eccentricity_deg: f32,
    /// The acuity limit at that eccentricity (degrees).
    pub limit_deg: f32,
    /// Distance from the ball's surface to the true mesh surface (m); negative: penetration.
    pub surface_m: f32,
    /// `surface_m` as a visual angle on the display (degrees).
    pub surface_deg: f32,
    /// Kinetic plus gravitational potential energy (J, y = 0 the zero of height).
    pub energy: f32,
    pub sleeping: bool,
    /// Whether it touches the mesh representation it collides with (within the skin + 1 mm).
    pub on_mesh: bool,
    pub switches: u64,
}

/// Timings of the last step (ms).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepTiming {
    /// The whole step: the choice, Rapier's step and the keep-out correction.
    pub step_ms: f64,
    /// The per-body choice of representation (0 in exact mode).
    pub choose_ms: f64,
    /// Rapier's collision detection (broad and narrow phase), from its own counters.
    pub collision_ms: f64,
    /// Bodies that collided with a coarse stand-in this step.
    pub coarse_bodies: u32,
    /// Bodies whose stand-ins were probed again this step (they moved past PROBE_SLACK_M).
    pub probes: u32,
}

/// The coarse representations, coarsest first; representation `len()` is the exact mesh.
enum Coarse {
    /// Cuts of the tree at these depths (their nodes' hulls or boxes).
    Cuts(Vec<u32>),
    /// These simplified levels (indices into `levels`).
    Levels {
        levels: Arc<Levels>,
        used: Vec<usize>,
    },
}

impl Coarse {
    fn len(&self) -> usize {
        match self {
            Coarse::Cuts(d) => d.len(),
            Coarse::Levels { used, .. } => used.len(),
        }
    }

    /// The depth of cut `f`, or the index of level `f`.
    fn label(&self, f: u32) -> u32 {
        match self {
            Coarse::Cuts(d) => d[f as usize],
            Coarse::Levels { used, .. } => used[f as usize] as u32,
        }
    }

    /// For levels, `Levels::clear_of` over those used; None for cuts (their probe walks node
    /// boxes, which that does not bound).
    fn clear_of(&self, p: Vec3) -> Option<f32> {
        match self {
            Coarse::Cuts(_) => None,
            Coarse::Levels { levels, used } => Some(levels.clear_of(used, p)),
        }
    }

    /// Whether `center` lies within `dist` of representation `f` (coarse).
    fn within(&self, tree: &Tree, f: u32, center: Vec3, dist: f32) -> bool {
        match self {
            Coarse::Cuts(d) => tree.within(d[f as usize], center, dist),
            Coarse::Levels { levels, used } => levels.levels[used[f as usize]].within(center, dist),
        }
    }
}

/// What the places of bodies on the image are computed from, made again when the view changes.
struct View {
    projector: Projector,
    /// The camera's right: display degrees per metre are measured along it.
    right: Vec3,
}

impl View {
    fn new(camera: &Camera, config: &Config) -> View {
        View {
            projector: camera.projector(config.width, config.height),
            right: (camera.target - camera.eye).cross(camera.up).normalize(),
        }
    }
}

pub struct World {
    pw: PhysicsWorld,
    balls: Vec<Ball>,
    tree: Arc<Tree>,
    proxy_origin: Origin,
    coarse: Coarse,
    /// The true surface, with pseudo-normals so that a point knows whether it is inside.
    truth: TriMesh,
    camera: Camera,
    view: View,
    config: Config,
    frontier: Vec<u32>,
    timing: StepTiming,
    steps: u64,
    probes: u32,
}

fn mesh_group(fine: u32, exact: u32) -> Group {
    Group::from_bits_retain(if fine == exact {
        G_EXACT
    } else {
        1 << (FIRST_COARSE_BIT + fine)
    })
}

fn ball_groups(fine: u32, exact: u32) -> InteractionGroups {
    InteractionGroups::new(
        Group::from_bits_retain(G_BALLS),
        Group::from_bits_retain(G_BALLS | G_PLANES) | mesh_group(fine, exact),
        InteractionTestMode::And,
    )
}

fn static_groups(g: Group) -> InteractionGroups {
    InteractionGroups::new(
        g,
        Group::from_bits_retain(G_BALLS),
        InteractionTestMode::And,
    )
}

fn check_ball(b: &BallSpec) -> Result<()> {
    check_finite(&format!("body '{}' centre", b.name), &b.center.to_array())?;
    if !(b.radius.is_finite() && b.radius > 0.0) {
        return Err(invalid(format!(
            "body '{}': radius must be finite and > 0, got {}",
            b.name, b.radius
        )));
    }
    Ok(())
}

impl World {
    /// Every sphere of `scene` becomes a dynamic ball, its meshes (as one) the static mesh, its
    /// planes static boxes, its camera the one eccentricity is measured through.
    pub fn from_scene(scene: &Scene, config: Config) -> Result<World> {
        let (mesh, _) = scene
            .combined_mesh()
            .ok_or_else(|| invalid("the scene has no mesh to collide with"))?;
        let balls: Vec<BallSpec> = scene
            .spheres
            .iter()
            .map(|s| BallSpec {
                name: s.name.clone(),
                center: s.center,
                radius: s.radius,
            })
            .collect();
        let planes: Vec<PlaneSpec> = scene
            .planes
            .iter()
            .map(|p| PlaneSpec {
                origin: p.origin,
                u: p.u,
                v: p.v,
                half_extent: p.half_extent,
            })
            .collect();
        World::new(&mesh, &planes, &balls, scene.camera, scene.bvh, config)
    }

    pub fn new(
        mesh: &Mesh,
        planes: &[PlaneSpec],
        balls: &[BallSpec],
        camera: Camera,
        bvh: BuildParams,
        config: Config,
    ) -> Result<World> {
        config.validate()?;
        camera.validate()?;
        if balls.is_empty() {
            return Err(invalid("no bodies to simulate: give at least one ball"));
        }
        for b in balls {
            check_ball(b)?;
        }
        for (i, b) in balls.iter().enumerate() {
            if balls[..i].iter().any(|o| o.name == b.name) {
                return Err(invalid(format!("two bodies are named '{}'", b.name)));
            }
        }
        mesh.check_closed()?;
        let mesh = &mesh.wound_outward()?;
        let verts: Vec<Vec3> = mesh.vertices().to_vec();
        let faces = mesh.faces().to_vec();
        let bad = |e| invalid(format!("Rapier rejects the mesh: {e:?}"));
        let truth = TriMesh::with_flags(
            verts.clone(),
            faces.clone(),
            TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
        )
        .map_err(bad)?;
        // 'auto' uses the cuts down to the tree's useful depth; a fixed depth, that one.
        let build_to = match config.depth {
            Depth::Auto => None,
            Depth::Fixed(k) => Some(k),
        };
        let cuts = config.mode == Mode::Perceptual && config.proxy != Kind::Offset;
        let (tree, mut proxy_origin) = if cuts {
            Tree::shared(mesh, bvh, &truth, config.proxy, build_to)?
        } else {
            (Arc::new(Tree::build(mesh, bvh, None)?), Origin::Built)
        };
        let coarse = match config.mode {
            Mode::Exact => Coarse::Cuts(vec![]),
            Mode::Perceptual if cuts => {
                let deepest = tree.depth.min(MAX_COARSE - 1);
                Coarse::Cuts(match config.depth {
                    Depth::Auto => (0..=tree.proxy_depth.min(deepest)).collect(),
                    Depth::Fixed(k) if k > deepest => {
                        return Err(invalid(format!(
                            "depth {k} is deeper than the mesh's BVH (its cuts go from 0 to \
                             {deepest})"
                        )))
                    }
                    Depth::Fixed(k) => vec![k],
                })
            }
            Mode::Perceptual => {
                let (levels, origin) = simplified::shared(mesh, &truth);
                proxy_origin = origin;
                let n = levels.levels.len().min(MAX_COARSE as usize);
                let used: Vec<usize> = match config.depth {
                    Depth::Auto => (0..n).collect(),
                    Depth::Fixed(k) if k as usize >= n => {
                        return Err(invalid(format!(
                            "level {k} does not exist: the mesh's simplified levels go from 0 \
                             (the coarsest) to {}",
                            n as i64 - 1
                        )))
                    }
                    Depth::Fixed(k) => vec![k as usize],
                };
                Coarse::Levels { levels, used }
            }
        };
        let exact = ColliderBuilder::trimesh_with_flags(
            verts,
            faces,
            TriMeshFlags::FIX_INTERNAL_EDGES_TWO_SIDED,
        )
        .map_err(bad)?;

        let mut pw = PhysicsWorld::new();
        let ground = pw.insert_body(RigidBodyBuilder::fixed());
        let n_exact = coarse.len() as u32;
        for f in 0..n_exact {
            let (co, skin) = match &coarse {
                Coarse::Cuts(d) => (
                    ColliderBuilder::compound(tree.parts(d[f as usize])),
                    config.skin_m,
                ),
                Coarse::Levels { levels, used } => {
                    let l = &levels.levels[used[f as usize]];
                    // Thickened by its reach: no true point is nearer a ball than the skin.
                    let co = ColliderBuilder::trimesh_with_flags(
                        l.vertices.clone(),
                        l.faces.clone(),
                        TriMeshFlags::FIX_INTERNAL_EDGES_TWO_SIDED,
                    )
                    .map_err(bad)?;
                    (co, config.skin_m + l.reach_m)
                }
            };
            let co = co
                .collision_groups(static_groups(mesh_group(f, n_exact)))
                .contact_skin(skin);
            pw.insert_collider(co, Some(ground));
        }
        let co = exact
            .collision_groups(static_groups(mesh_group(n_exact, n_exact)))
            .contact_skin(config.skin_m);
        pw.insert_collider(co, Some(ground));
        for p in planes {
            let n = p.u.cross(p.v).normalize();
            let rot = Quat::from_mat3(&Mat3::from_cols(p.u.normalize(), p.v.normalize(), n));
            let co =
                ColliderBuilder::cuboid(p.half_extent.0, p.half_extent.1, PLANE_HALF_THICKNESS_M)
                    .position(Pose::from_parts(p.origin - n * PLANE_HALF_THICKNESS_M, rot))
                    .collision_groups(static_groups(Group::from_bits_retain(G_PLANES)))
                    .contact_skin(config.skin_m);
            pw.insert_collider(co, Some(ground));
        }
        pw.integration_parameters.dt = config.dt;
        // Normalised by the length unit, which is 1 m here.
        pw.integration_parameters.normalized_allowed_linear_error = ALLOWED_LINEAR_ERROR_M;
        // Recycling keeps a pair's contacts while the ball moves less than 5 cm against the
        // mesh: a ball falling onto a triangle its stale contacts do not include passes through
        // it (measured: 16 mm through a level's skin, onto the true surface, at 2 m/s).
        pw.integration_parameters.contact_recycling = false;
        let mut w = World {
            pw,
            balls: Vec::new(),
            tree,
            proxy_origin,
            coarse,
            truth,
            camera,
            view: View::new(&camera, &config),
            config,
            frontier: Vec::new(),
            timing: StepTiming::default(),
            steps: 0,
            probes: 0,
        };
        for b in balls {
            w.insert_ball(b);
        }
        w.choose_all();
        Ok(w)
    }

    fn exact(&self) -> u32 {
        self.coarse.len() as u32
    }

    fn insert_ball(&mut self, b: &BallSpec) {
        let exact = self.exact();
        let (body, collider) = self.pw.insert(
            // Soft CCD: Rapier sweeps a body moving more than half its thickness per step against static
            // colliders on its own; slower ones would still sink into the mesh on impact (one
            // step's travel, up to a radius) before the solver pushes them out. Soft CCD makes
            // contacts ahead along the velocity so the solver stops them at the surface.
            RigidBodyBuilder::dynamic()
                .translation(b.center)
                .soft_ccd_prediction(self.config.soft_ccd_m)
                .angular_damping(ANGULAR_DAMPING),
            ColliderBuilder::ball(b.radius).collision_groups(ball_groups(exact, exact)),
        );
        self.balls.push(Ball {
            name: b.name.clone(),
            body,
            collider,
            radius: b.radius,
            fine: exact,
            switches: 0,
            probe: None,
            stuck: None,
            seen: None,
        });
    }

    /// Adds a ball; a bad one (non-finite centre, radius <= 0, a taken name) changes nothing.
    pub fn add_ball(&mut self, b: &BallSpec) -> Result<()> {
        check_ball(b)?;
        if self.balls.iter().any(|o| o.name == b.name) {
            return Err(invalid(format!("a body is already named '{}'", b.name)));
        }
        self.insert_ball(b);
        Ok(())
    }

    /// Puts a body at `center` with velocity `velocity` (and no spin), awake.
    pub fn place(&mut self, name: &str, center: Vec3, velocity: Vec3) -> Result<()> {
        check_finite("center", &center.to_array())?;
        check_finite("velocity", &velocity.to_array())?;
        let i = self.index(name)?;
        let rb = &mut self.pw.bodies[self.balls[i].body];
        rb.set_translation(center, true);
        rb.set_linvel(velocity, true);
        rb.set_angvel(Vec3::ZERO, true);
        Ok(())
    }

    fn index(&self, name: &str) -> Result<usize> {
        self.balls
            .iter()
            .position(|b| b.name == name)
            .ok_or_else(|| {
                invalid(format!(
                    "no body named '{name}'; the world has {:?}",
                    self.names()
                ))
            })
    }

    pub fn names(&self) -> Vec<String> {
        self.balls.iter().map(|b| b.name.clone()).collect()
    }

    pub fn len(&self) -> usize {
        self.balls.len()
    }

    pub fn is_empty(&self) -> bool {
        self.balls.is_empty()
    }

    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The deepest level of the mesh's BVH (the root is 0).
    pub fn tree_depth(&self) -> u32 {
        self.tree.depth
    }

    /// The worst gap over the whole cut at depth `d` (m); None where no proxies were built
    /// (exact mode, or deeper than a fixed depth).
    pub fn cut_gap(&self, d: u32) -> Option<f32> {
        let cuts = matches!(self.coarse, Coarse::Cuts(_));
        let g = (cuts && self.config.mode == Mode::Perceptual && d <= self.tree.depth)
            .then(|| self.tree.cut_gap(d))?;
        g.is_finite().then_some(g)
    }

    /// The deepest cut with proxies; None in exact mode and for simplified levels.
    pub fn proxy_depth(&self) -> Option<u32> {
        let cuts = matches!(self.coarse, Coarse::Cuts(_));
        (cuts && self.config.mode == Mode::Perceptual).then_some(self.tree.proxy_depth)
    }

    /// The simplified levels built for the mesh (proxy "offset"), coarsest first; empty for
    /// the other kinds.
    pub fn proxy_levels(&self) -> Vec<LevelStats> {
        match &self.coarse {
            Coarse::Levels { levels, .. } => levels.levels.iter().map(Level::stats).collect(),
            Coarse::Cuts(_) => vec![],
        }
    }

    /// What building the coarse proxies took and gave (all zero in exact mode), and where
    /// this world's came from.
    pub fn proxy_stats(&self) -> (ProxyStats, Origin) {
        let stats = match &self.coarse {
            Coarse::Levels { levels, .. } => levels.stats(),
            Coarse::Cuts(_) => self.tree.stats,
        };
        (stats, self.proxy_origin.clone())
    }

    pub fn set_camera(&mut self, camera: Camera) -> Result<()> {
        camera.validate()?;
        self.camera = camera;
        self.forget_places();
        Ok(())
    }

    /// The image and display the eccentricities are measured on, when the view changes (a
    /// resized window); the simulation goes on unchanged.
    pub fn set_view(
        &mut self,
        width: u32,
        height: u32,
        display: crate::schedule::Display,
    ) -> Result<()> {
        let config = Config {
            width,
            height,
            display,
            ..self.config
        };
        config.validate()?;
        self.config = config;
        self.forget_places();
        Ok(())
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    pub fn timing(&self) -> StepTiming {
        self.timing
    }

    /// Body centres.
    pub fn positions(&self) -> Vec<Vec3> {
        self.balls
            .iter()
            .map(|b| self.pw.bodies[b.body].translation())
            .collect()
    }

    /// Where a point is in the image (pixels), None behind the eye.
    fn pixel(&self, p: Vec3) -> Option<(f32, f32)> {
        self.view.projector.project(p)
    }

    /// (eccentricity from `gaze`, display degrees per metre) of a point.
    fn view(&self, p: Vec3, gaze: (f32, f32)) -> (f32, f32) {
        let (a, dpm) = self.place_of(p);
        (self.eccentricity(a, gaze), dpm)
    }

    /// (the pixel of a point, None behind the eye; display degrees per metre there).
    fn place_of(&self, p: Vec3) -> Place {
        let c = &self.config;
        let (Some(a), Some(b)) = (
            self.pixel(p),
            self.pixel(p + self.view.right * PROBE_LENGTH_M),
        ) else {
            return (None, 0.0);
        };
        let d = &c.display;
        (
            Some(a),
            d.angle_deg(c.width, c.height, a, b) / PROBE_LENGTH_M,
        )
    }

    fn eccentricity(&self, pixel: Option<(f32, f32)>, gaze: (f32, f32)) -> f32 {
        let c = &self.config;
        pixel.map_or(BEHIND_DEG, |a| {
            c.display.angle_deg(c.width, c.height, gaze, a)
        })
    }

    /// Body `i`'s (pixel, display degrees per metre), from where it was last seen if it has
    /// not moved.
    fn seen(&mut self, i: usize) -> Place {
        let p = self.pw.bodies[self.balls[i].body].translation();
        match self.balls[i].seen {
            Some((at, place)) if at == p => place,
            _ => {
                let place = self.place_of(p);
                self.balls[i].seen = Some((p, place));
                place
            }
        }
    }

    /// The view changed: every body's place on the image is measured again.
    fn forget_places(&mut self) {
        self.view = View::new(&self.camera, &self.config);
        for b in &mut self.balls {
            b.seen = None;
        }
    }

    fn check_gaze(&self, gaze: (f32, f32)) -> Result<()> {
        check_finite("gaze", &[gaze.0, gaze.1])
    }

    /// One step of `config.dt` with the gaze at `gaze` (image pixels, top-left origin).
    /// A non-finite gaze changes nothing.
    pub fn step(&mut self, gaze: (f32, f32)) -> Result<()> {
        self.check_gaze(gaze)?;
        let t0 = Instant::now();
        self.probes = 0;
        let coarse = if self.config.mode == Mode::Perceptual {
            self.choose(gaze)
        } else {
            0
        };
        let t1 = Instant::now();
        self.pw.step();
        self.keep_out();
        let t2 = Instant::now();
        self.timing = StepTiming {
            step_ms: (t2 - t0).as_secs_f64() * 1e3,
            choose_ms: (t1 - t0).as_secs_f64() * 1e3,
            collision_ms: self
                .pw
                .physics_pipeline
                .counters
                .stages
                .collision_detection_time
                .time_ms(),
            coarse_bodies: coarse,
            probes: self.probes,
        };
        self.steps += 1;
        Ok(())
    }

    /// Rapier's contacts are soft and linearised once per step: an impact, a fast roll over
    /// concave curvature or a ball landing on a resting one can press a ball up to about a
    /// millimetre past the contact skin into what it collides with for a step or two: into the
    /// true surface for an exact ball, and for a coarse one too where its hull's faces are the
    /// mesh's own (wherever the surface is convex). After each step, such a ball is put back on
    /// the surface and its inward velocity removed (which takes energy out, never adds it). In
    /// a concave crease, out of one face can be into the next: the projection is repeated from
    /// where the ball was put, up to KEEP_OUT_PASSES times. Sleeping balls have not moved, so
    /// they are not queried.
    fn keep_out(&mut self) {
        for b in &self.balls {
            let rb = &mut self.pw.bodies[b.body];
            if rb.is_sleeping() {
                continue;
            }
            let (start, mut p, mut v) = (rb.translation(), rb.translation(), rb.linvel());
            for _ in 0..KEEP_OUT_PASSES {
                let Some(proj) = self
                    .truth
                    .project_local_point_with_max_dist(p, false, b.radius)
                else {
                    break;
                };
                let to = p - proj.point;
                let d = to.length();
                // The outward normal at the nearest point: towards the centre when it is outside.
                let n = if proj.is_inside { -to } else { to } / d;
                if !n.is_finite() || (!proj.is_inside && d >= b.radius - KEEP_OUT_SLACK_M) {
                    break;
                }
                p = proj.point + n * b.radius;
                v -= n * v.dot(n).min(0.0);
            }
            if p != start {
                rb.set_translation(p, true);
                rb.set_linvel(v, true);
            }
        }
    }

    /// At creation: every body as coarse as it may be with no gaze on it.
    fn choose_all(&mut self) {
        if self.config.mode == Mode::Perceptual {
            for i in 0..self.balls.len() {
                let f = self.next_rep(i, BEHIND_DEG, 0.0);
                self.set_rep(i, f);
            }
        }
    }

    /// Picks every body's representation for the next step; returns how many are coarse.
    fn choose(&mut self, gaze: (f32, f32)) -> u32 {
        let mut coarse = 0;
        for i in 0..self.balls.len() {
            let (pixel, dpm) = self.seen(i);
            let ecc = self.eccentricity(pixel, gaze);
            let f = self.next_rep(i, ecc, dpm);
            self.set_rep(i, f);
            coarse += u32::from(f != self.exact());
        }
        coarse
    }

    fn set_rep(&mut self, i: usize, f: u32) {
        let exact = self.exact();
        let b = &mut self.balls[i];
        if f == b.fine {
            return;
        }
        let finer = f > b.fine;
        b.fine = f;
        b.switches += 1;
        self.pw.colliders[b.collider].set_collision_groups(ball_groups(f, exact));
        if finer {
            // Asleep on a coarse box, it must wake to settle onto the finer surface.
            self.pw.bodies[b.body].wake_up(true);
        }
    }

    /// The representation body `i` should use next at eccentricity `ecc`, where the display
    /// shows `dpm` degrees per metre.
    fn next_rep(&mut self, i: usize, ecc: f32, dpm: f32) -> u32 {
        let exact = self.exact();
        let cur = self.balls[i].fine;
        let c = self.config;
        let inner = c.fovea_deg + c.margin_deg;
        let outer = inner + c.hysteresis_deg;
        // Inside the fovea (and its margin): exact; inside the band: no coarsening.
        if ecc < inner || (ecc < outer && cur == exact) {
            return exact;
        }
        let center = self.pw.bodies[self.balls[i].body].translation();
        let radius = self.balls[i].radius;
        let (need, allow) = match c.depth {
            Depth::Fixed(_) => (0, if ecc < outer { exact } else { 0 }),
            Depth::Auto => {
                let gaps = &self.probed(i).gap;
                // A body on a proxy rests up to its gap plus the skin above the true surface; no
                // proxy in reach (gap 0) leaves nothing to misplace.
                let first_ok = |e: f32| {
                    gaps.iter()
                        .position(|&g| g == 0.0 || g * dpm <= mar_deg(e))
                        .map_or(exact, |f| f as u32)
                };
                let need = first_ok(ecc);
                let allow = if ecc < outer {
                    exact
                } else {
                    first_ok(ecc - c.hysteresis_deg)
                };
                (need, allow.max(need))
            }
        };
        let tried = (center, cur, allow);
        if cur > allow && self.balls[i].stuck == Some(tried) {
            return cur;
        }
        let (tree, coarse) = (&self.tree, &self.coarse);
        let f = choice::next(cur, need, allow, exact, |f| {
            coarse.within(tree, f, center, radius)
        });
        self.balls[i].stuck = (f == cur && cur > allow).then_some(tried);
        f
    }

    /// Body `i`'s probe of the coarse stand-ins near it, made again only when its reach has left
    /// the last one's.
    fn probed(&mut self, i: usize) -> &Probed {
        let c = self.config;
        let rb = &self.pw.bodies[self.balls[i].body];
        let center = rb.translation();
        // Proxies the ball can reach before the next choice: Rapier makes contacts up to its
        // prediction distance (plus the skin) before touching.
        let ahead = self.pw.integration_parameters.prediction_distance() + c.skin_m;
        let need = self.balls[i].radius + rb.linvel().length() * c.dt + ahead;
        let valid = self.balls[i]
            .probe
            .as_ref()
            .is_some_and(|p| center.distance(p.at) + need <= p.reach);
        if !valid {
            self.probes += 1;
            let reach = need + PROBE_SLACK_M;
            let n = self.coarse.len();
            // Off the mesh (in the air, on the floor) the last probe found nothing: one distance
            // query may show that no stand-in is near for a while yet.
            let was_clear = self.balls[i].probe.as_ref().is_none_or(|p| p.clear());
            if was_clear {
                if let Some(clear) = self.coarse.clear_of(center) {
                    if clear >= reach {
                        self.balls[i].probe = Some(Probed {
                            at: center,
                            reach: clear,
                            gap: vec![0.0; n],
                        });
                        return self.balls[i].probe.as_ref().expect("just set");
                    }
                }
            }
            let mut gap = Vec::with_capacity(n);
            let with_skin = |g: f32| if g == 0.0 { 0.0 } else { g + c.skin_m };
            match &self.coarse {
                Coarse::Cuts(_) => {
                    let mut frontier = std::mem::take(&mut self.frontier);
                    self.tree.probe(center, reach, &mut frontier, |_, p| {
                        gap.push(with_skin(p.gap));
                        gap.len() < n
                    });
                    self.frontier = frontier;
                }
                Coarse::Levels { levels, used } => gap.extend(
                    used.iter()
                        .map(|&l| with_skin(levels.levels[l].rest_gap_near(center, reach))),
                ),
            }
            self.balls[i].probe = Some(Probed {
                at: center,
                reach,
                gap,
            });
        }
        self.balls[i].probe.as_ref().expect("probed above")
    }

    /// Every body's state, measured against the true surface and the gaze.
    pub fn states(&self, gaze: (f32, f32)) -> Result<Vec<BodyState>> {
        self.check_gaze(gaze)?;
        let exact = self.exact();
        let g = self.pw.gravity;
        Ok(self
            .balls
            .iter()
            .map(|b| {
                let rb = &self.pw.bodies[b.body];
                let p = rb.translation();
                let (ecc, dpm) = self.view(p, gaze);
                let proj = self.truth.project_local_point(p, false);
                let d = (p - proj.point).length();
                let surface_m = if proj.is_inside { -d } else { d } - b.radius;
                // Touching (within the skin, + TOUCH_M) the representation it collides with,
                // measured on the geometry: Rapier's own contacts include speculative ones up
                // to its prediction distance (2 cm) away.
                let touch = b.radius + self.config.skin_m + TOUCH_M;
                let on_mesh = if b.fine == exact {
                    surface_m + b.radius <= touch
                } else {
                    self.coarse.within(&self.tree, b.fine, p, touch)
                };
                BodyState {
                    center: p,
                    velocity: rb.linvel(),
                    depth: (b.fine != exact).then(|| self.coarse.label(b.fine)),
                    eccentricity_deg: ecc,
                    limit_deg: mar_deg(ecc),
                    surface_m,
                    surface_deg: surface_m * dpm,
                    energy: rb.kinetic_energy() - rb.mass() * g.dot(p),
                    sleeping: rb.is_sleeping(),
                    on_mesh,
                    switches: b.switches,
                }
            })
            .collect())
    }
}
