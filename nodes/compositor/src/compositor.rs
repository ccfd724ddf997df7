//! The compositing stage: Gr (with Ic) + auxiliary buffers + the light estimate in, the AR frame
//! out — rasterise the virtual objects into every buffer (G′) → Rd on Gr, R′d and R′i on G′ →
//! eqs 13–15 into the camera image.
//!
//! A frame is produced every time: an estimate with confidence 0 shades under an ambient light
//! ([`LightUsed::Ambient`]); only malformed inputs (no color, parts of different sizes, an
//! orthographic Gr) are errors.
use crate::config::{CompositorConfig, Shadows, SECTION};
use crate::differential::{self, Buffers};
use crate::directional::{self, Casters, Cone, Sun};
use crate::error::CompositorError;
use crate::indirect::Sources;
use crate::mesh::{self, PlacedObject};
use crate::raster::{self, REAL};
use crate::shading::{self, Light, LightUsed};
use crate::silhouette;
use crate::tonemap::ToneMapper;
use arlight_core::sh::ShCoeffs;
use arlight_core::shading_input::check_shading_inputs;
use arlight_core::{ColorImage, GBuffer, Image, LightEstimate, Stage};
use arlight_illumination::bounce::FarMarch;
use arlight_illumination::shadow::RealMarch;
use arlight_illumination::{RadianceTransfer, TransferMode};
use glam::{Affine3A, Vec3};
use std::f32::consts::PI;
use std::sync::Arc;
use tracing::info_span;

/// Sample radii within which a real surface sj counts as blocking a sample (eq 8's depth test,
/// [`arlight_illumination::Occluders::with_reach`]). A buffer's depth test finds whatever
/// surface lies in front of yj along that buffer's ray, and in a side view that is often an
/// object across the table: the desk's blue box, 65 cm from a virtual sphere, "blocked" a third
/// of the sphere's upper directions in the left view and took their light away. Two radii, not
/// one, because the first surface a view shows may be the far face of an occluder that reaches
/// the segment (the top of a shelf above the object).
const OCCLUDER_REACH: f32 = 2.0;

/// One frame for the compositor.
#[derive(Debug, Clone)]
pub struct CompositorInput {
    /// Gr from the depth filter, with color Ic, at the frame's tracked pose.
    pub gr: GBuffer,
    /// The auxiliary buffers of the volume (left, right, top, light view), shared with the
    /// illumination stage's input.
    pub aux: Arc<Vec<GBuffer>>,
    /// The illumination stage's estimate for this frame.
    pub light: LightEstimate,
}

/// The AR frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Composite {
    /// Ifinal = Id + Ii (eq 15), rgb8 sRGB, the camera's size.
    pub image: ColorImage,
    /// 1 where a virtual object is visible, 0 elsewhere.
    pub virtual_mask: Image<u8>,
    /// T(R′d) − T(Rd) on real pixels (Id/Ic − 1; negative in shadows), 0 elsewhere.
    pub shadow: Image<f32>,
    /// Which light shaded the frame.
    pub light: LightUsed,
}

/// The intermediate buffers of one frame, for inspection and tests.
#[derive(Debug, Clone)]
pub struct Layers {
    /// G′: Gr with the virtual objects rasterised in (depth test).
    pub g_prime: GBuffer,
    /// The auxiliary buffers with the virtual objects.
    pub aux_prime: Vec<GBuffer>,
    /// Per view (G′, then the auxiliary buffers): the object seen, [`REAL`] for real geometry.
    pub labels: Vec<Image<u16>>,
    /// Rd = T·l on Gr; NaN where no surface.
    pub rd: Image<f32>,
    /// R′d = T′·l on G′.
    pub rd_prime: Image<f32>,
    /// `shadows: directional`: the direct term a·max(0, n·LD)·V on Gr and on G′ (inside Rd and
    /// R′d); `None` otherwise or without a dominant light.
    pub direct: Option<(Image<f32>, Image<f32>)>,
    /// R′i where light interaction involves virtual geometry (eq 14), 0 elsewhere.
    pub ri_prime: Image<Vec3>,
    pub light: Light,
    pub tone: ToneMapper,
}

/// The compositor with its virtual objects placed and its sampling pattern built.
#[derive(Debug, Clone)]
pub struct Compositor {
    config: CompositorConfig,
    objects: Vec<PlacedObject>,
    casters: Casters,
    transfer: RadianceTransfer,
}

impl Compositor {
    /// Validates `config`, tessellates or loads every object (a bad OBJ is an error here, not
    /// per frame) and builds the sampling pattern.
    pub fn new(config: CompositorConfig) -> Result<Self, CompositorError> {
        config.validate()?;
        let objects = config
            .objects
            .iter()
            .map(mesh::place)
            .collect::<Result<Vec<_>, _>>()?;
        let transfer = config.transfer.radiance_transfer()?;
        let casters = Casters::new(&objects);
        Ok(Self {
            config,
            objects,
            casters,
            transfer,
        })
    }

    pub fn config(&self) -> &CompositorConfig {
        &self.config
    }

    /// The virtual objects as placed in the world.
    pub fn objects(&self) -> &[PlacedObject] {
        &self.objects
    }

    /// The intermediate buffers of `input`.
    pub fn layers(&self, input: &CompositorInput) -> Result<Layers, CompositorError> {
        let _span = info_span!("compositor_layers").entered();
        let color = check_inputs(input)?;
        // Per view (Gr, then the auxiliary buffers): the virtual objects alone, and G′.
        let (mut views, mut labels) = (Vec::new(), Vec::new());
        let (mut layers, mut layer_labels) = (Vec::new(), Vec::new());
        {
            let _span = info_span!("rasterize").entered();
            for real in std::iter::once(&input.gr).chain(input.aux.iter()) {
                let layer = raster::rasterize(&self.objects, &real.projection, &real.t_world_view);
                let (merged, label) = raster::merge(real, &layer);
                let (alone, objects) = raster::layer_buffer(real, layer);
                layers.push(alone);
                layer_labels.push(objects);
                views.push(merged);
                labels.push(label);
            }
        }
        let light = Light::for_frame(&input.light, &input.gr);
        let mode = self.config.mode;
        // `directional`: the direct term shades the dominant light, the estimate's ambient the rest.
        let sun = light
            .dominant
            .filter(|_| self.config.shadows == Shadows::Directional)
            .map(|(d, a)| Sun {
                cone: Cone::new(d, self.config.light_radius_deg, self.config.shadow_rays),
                intensity: a,
                casters: &self.casters,
                march: self.config.real_shadows.then(|| {
                    RealMarch::new(
                        std::iter::once(&input.gr).chain(input.aux.iter()),
                        self.config.real_shadow_distance,
                    )
                }),
            });
        let sh: ShCoeffs = match &sun {
            Some(_) => light.ambient,
            None => light.sh,
        };
        let reach = self.config.transfer.sample_radius;
        let g_prime = &views[0];
        let (zone, real_zone, virtual_zone) = {
            let _span = info_span!("zone").entered();
            let exact = mode == TransferMode::Full && self.config.shadows == Shadows::Directional;
            let zone = shading::zone(
                g_prime,
                &labels[0],
                &self.casters,
                reach,
                sun.as_ref().map(|s| &s.cone),
                exact.then(|| self.transfer.pattern().omega()),
            );
            let (real, virt) = (shading::only(&zone, true), shading::only(&zone, false));
            (zone, real, virt)
        };
        let real = self
            .transfer
            .occluders(&input.gr, &input.aux)
            .with_reach(OCCLUDER_REACH * reach);
        let merged = self
            .transfer
            .occluders(g_prime, &views[1..])
            .with_reach(OCCLUDER_REACH * reach);
        let virtual_only = self
            .transfer
            .occluders(&layers[0], &layers[1..])
            .with_reach(reach);
        let world_from_view: Vec<Affine3A> =
            views.iter().map(|v| v.t_world_view.to_affine()).collect();
        let albedo: Vec<Vec3> = self.objects.iter().map(|o| o.albedo).collect();
        let n = self.config.transfer.n_directions as f32;
        // The sources of the bounce light: on real pixels the virtual objects alone (their
        // layers), on virtual pixels everything in G′.
        let sources = light
            .dominant
            .filter(|_| self.config.indirect)
            .map(|(d, i)| Sources {
                views: &layers,
                world_from_view: &world_from_view,
                labels: Some(&layer_labels),
                albedo: &albedo,
                color,
                toward_light: d,
                intensity: i,
                reference_albedo: self.config.transfer.reference_albedo,
                solid_angle: 4.0 * PI / n,
            });
        let real_px = shading::real_pixels(
            &self.transfer,
            &real,
            &virtual_only,
            (self.config.shadows == Shadows::Directional).then_some(&self.casters),
            g_prime,
            &real_zone,
            mode,
            &sh,
            sources.as_ref(),
        );
        let v_real = sun
            .as_ref()
            .map(|sun| directional::real_visibility(&input.gr, &real_zone, sun, mode));
        let direct = sun.as_ref().zip(v_real.as_ref()).map(|(sun, vr)| {
            let vv = directional::virtual_real_visibility(g_prime, &virtual_zone, sun);
            directional::direct_terms(g_prime, &zone, sun, vr, &vv)
        });
        let direct_rd = direct.as_ref().map(|d| d.par_map(|x| x[0]));
        let direct_prime = direct.as_ref().map(|d| d.par_map(|x| x[1]));
        let rd = shading::finish(&real_px.par_map(|x| x[0]), direct_rd.as_ref());
        // Behind a virtual object G′ shows no real surface; Gr does (the table under a sphere).
        let real_gr = self
            .transfer
            .occluders(&input.gr, &[])
            .with_reach(OCCLUDER_REACH * reach);
        let gr_from_view = [world_from_view[0]];
        let far = FarMarch::new(&input.gr);
        let virtual_px = shading::virtual_pixels(
            &self.transfer,
            &merged,
            g_prime,
            &virtual_zone,
            mode,
            &sh,
            sources
                .map(|src| {
                    let seen = Sources {
                        views: &views,
                        labels: Some(&labels),
                        ..src
                    };
                    let behind = Sources {
                        views: std::slice::from_ref(&input.gr),
                        world_from_view: &gr_from_view,
                        labels: None,
                        ..src
                    };
                    (seen, behind)
                })
                .as_ref()
                .map(|(seen, behind)| (seen, (&real_gr, behind), &far)),
        );
        let _span_combine = info_span!("combine_layers").entered();
        // On a real pixel a virtual object only takes light away (its bounce is R′i): where l
        // is negative in the directions it blocks (SH ringing beside a strong light),
        // (T′ − T)·l would brighten the surface, so R′d stays at most Rd.
        let rd_prime_sh = Image::par_from_fn(color.width(), color.height(), |u, v| {
            let (a, b) = (real_px.get(u, v), virtual_px.get(u, v));
            if *labels[0].get(u, v) == REAL {
                a[0] + a[1].min(0.0)
            } else {
                b[0]
            }
        });
        let ri_prime = Image::par_from_fn(color.width(), color.height(), |u, v| {
            let x = if *labels[0].get(u, v) == REAL {
                &real_px.get(u, v)[2..5]
            } else {
                &virtual_px.get(u, v)[1..4]
            };
            let ri = Vec3::new(x[0], x[1], x[2]);
            if ri.is_finite() {
                ri
            } else {
                Vec3::ZERO
            }
        });
        let rd_prime = shading::finish(&rd_prime_sh, direct_prime.as_ref());
        let tone = ToneMapper::new(
            self.config.tone_map,
            self.config.key,
            &shading::tone_samples(&self.transfer, &real, &input.gr, &sh, sun.as_ref()),
        );
        let direct = direct_rd.zip(direct_prime);
        let mut views = views.into_iter();
        Ok(Layers {
            g_prime: views.next().expect("G′ is view 0"),
            aux_prime: views.collect(),
            labels,
            rd,
            rd_prime,
            direct,
            ri_prime,
            light,
            tone,
        })
    }

    /// The AR frame of `input`.
    pub fn composite(&self, input: &CompositorInput) -> Result<Composite, CompositorError> {
        let _span = info_span!("compositor").entered();
        let color = check_inputs(input)?;
        let (w, h) = (color.width(), color.height());
        let untouched = || Composite {
            image: color.clone(),
            virtual_mask: Image::filled(w, h, 0),
            shadow: Image::filled(w, h, 0.0),
            light: Light::for_frame(&input.light, &input.gr).used,
        };
        if self.objects.is_empty() {
            return Ok(untouched());
        }
        let layers = self.layers(input)?;
        // `directional` casts shadow rays against the virtual meshes themselves, wherever they
        // are: an object that no buffer sees (outside the frustum and every auxiliary view) still
        // shadows what is in view. Only the SSDO's occlusion needs a view to see the object.
        let casts_unseen = layers.direct.is_some() && !self.casters.is_empty();
        if !casts_unseen
            && layers
                .labels
                .iter()
                .all(|l| l.as_slice().iter().all(|&x| x == REAL))
        {
            // No view sees a virtual object: G′ = Gr everywhere, nothing changes.
            return Ok(untouched());
        }
        let albedo: Vec<Vec3> = self.objects.iter().map(|o| o.albedo).collect();
        let (image, shadow) = differential::combine(
            &Buffers {
                color,
                labels: &layers.labels[0],
                rd: &layers.rd,
                rd_prime: &layers.rd_prime,
                ri_prime: &layers.ri_prime,
                albedo: &albedo,
                reference_albedo: self.config.transfer.reference_albedo,
            },
            &layers.tone,
        );
        let image = silhouette::smooth_outlines(image, &layers.labels[0], &input.gr, &self.casters);
        Ok(Composite {
            image,
            virtual_mask: layers.labels[0].map(|&l| u8::from(l != REAL)),
            shadow,
            light: layers.light.used,
        })
    }
}

/// Gr must be a valid perspective buffer with color; aux buffers must be valid.
fn check_inputs(input: &CompositorInput) -> Result<&ColorImage, CompositorError> {
    let needs = "differential rendering modulates the camera image";
    let (_, color) = check_shading_inputs(&input.gr, &input.aux, needs)?;
    Ok(color)
}

impl Stage for Compositor {
    type Input = CompositorInput;
    type Output = Composite;
    type Error = CompositorError;

    fn name(&self) -> &'static str {
        SECTION
    }

    fn process(&mut self, input: CompositorInput) -> Result<Composite, CompositorError> {
        self.composite(&input)
    }
}
