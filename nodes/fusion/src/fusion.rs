//! The fusion stage (Fig. 2c): depth in; the tracked pose, its status, Gv and the auxiliary
//! buffers out. Per frame: build the tracking pyramid, track against the previous frame's Gv (or
//! bootstrap the first frame's pose), integrate when the pose is trusted, raycast Gv at the
//! pose, and every few frames the auxiliary views.
use crate::config::{Backend, FusionConfig, SECTION};
use crate::error::{FusionError, SetupError};
use crate::gpu::GpuIntegrator;
use crate::icp::{IcpResult, Photometric};
use crate::integrate::ProjectiveIntegrator;
use crate::photometric::IntensityPyramid;
use crate::pyramid::{DepthPyramid, LEVELS};
use crate::raycast::{RayStarts, RaycastView, Raycaster};
use crate::tracking::{Tracker, TrackingStatus};
use crate::views::aux_views;
use crate::volume::TsdfVolume;
use arlight_core::{ColorImage, DepthImage, GBuffer, Intrinsics, Se3, Stage};
use glam::DVec3;
use std::sync::Arc;
use tracing::info_span;

/// One frame for fusion.
#[derive(Debug, Clone)]
pub struct FusionInput {
    /// Dc, metres, NaN = no measurement.
    pub depth: DepthImage,
    /// The depth camera, whose size the depth image must have.
    pub intrinsics: Intrinsics,
    /// The source's ground-truth pose of this frame, when it has one. Used to bootstrap the
    /// first frame (after start or reset) instead of `fusion.initial_pose`; ignored afterwards.
    pub first_pose: Option<Se3>,
    /// The dominant light's direction (world, from the scene towards the light) from the latest
    /// illumination estimate, for the "light" auxiliary view.
    pub light_direction: Option<DVec3>,
    /// Ic registered to the depth, at its size, when the source has colour: tracking adds the
    /// photometric term against the previous frame's colour (`tracking.photometric_weight`),
    /// which pins what depth alone leaves free (the spin of a sphere on a plane).
    pub color: Option<ColorImage>,
}

/// What fusion produced for one frame.
#[derive(Debug, Clone)]
pub struct FusionOutput {
    /// The camera pose of this frame (the last good one when not tracked).
    pub t_world_camera: Se3,
    pub status: TrackingStatus,
    /// The alignment behind `status` (`None` when bootstrapped).
    pub icp: Option<IcpResult>,
    /// Gv: V raycast at `t_world_camera` (view "camera", weights = integration weight).
    pub gv: Arc<GBuffer>,
    /// The auxiliary orthographic buffers, on the frames they were updated; empty otherwise or
    /// when disabled.
    pub aux: Vec<GBuffer>,
}

/// The fusion stage: owns V and the tracking state.
#[derive(Debug)]
pub struct Fusion {
    config: FusionConfig,
    volume: TsdfVolume,
    integrator: ProjectiveIntegrator,
    /// The WGSL integration when `backend: wgpu`.
    gpu: Option<GpuIntegrator>,
    tracker: Tracker,
    /// Gv of the previous frame: the model the next frame is tracked against.
    previous_gv: Option<Arc<GBuffer>>,
    /// The previous frame's intensity when it had colour and was integrated (so Gv was raycast
    /// at the pose it was seen from): the photometric term's reference.
    previous_intensity: Option<IntensityPyramid>,
    frames: u64,
}

impl Fusion {
    /// A stage with `config`, rejected when [`FusionConfig::validate`] rejects it. Allocates V
    /// (4·2 bytes per voxel: 128 MiB at 256³). With `backend: wgpu`, also rejected when no
    /// Vulkan device can be had or V does not fit one of its storage bindings.
    pub fn new(config: FusionConfig) -> Result<Self, SetupError> {
        config.validate()?;
        let gpu = match config.backend {
            Backend::Cpu => None,
            Backend::Wgpu => Some(GpuIntegrator::new(config.depth_range)?),
        };
        if let Some(gpu) = &gpu {
            gpu.check_volume(config.volume.resolution)?;
        }
        Ok(Self {
            volume: TsdfVolume::new(&config.volume)?,
            integrator: ProjectiveIntegrator::new(config.depth_range),
            gpu,
            tracker: Tracker::new(&config.tracking),
            previous_gv: None,
            previous_intensity: None,
            frames: 0,
            config,
        })
    }

    pub fn config(&self) -> &FusionConfig {
        &self.config
    }

    /// The volume V.
    pub fn volume(&self) -> &TsdfVolume {
        &self.volume
    }

    /// Whether the next [`Fusion::fuse`] raycasts the auxiliary buffers (and so uses its
    /// `light_direction`).
    pub fn updates_aux_next(&self) -> bool {
        let aux = &self.config.aux;
        aux.enabled && self.frames.is_multiple_of(aux.every_n_frames as u64)
    }

    /// Clears V and tracking: the next frame bootstraps again (the node's reset service).
    pub fn reset(&mut self) {
        self.volume.reset();
        self.tracker = Tracker::new(&self.config.tracking);
        self.previous_gv = None;
        self.previous_intensity = None;
        self.frames = 0;
    }

    /// Processes one frame (see the module docs). Errors, before touching any state, when the
    /// intrinsics are impossible, the depth or colour image's size differs from them, or no pixel
    /// has a usable depth.
    pub fn fuse(&mut self, input: FusionInput) -> Result<FusionOutput, FusionError> {
        let _span = info_span!("fusion", frame = self.frames).entered();
        let FusionInput {
            depth,
            intrinsics: k,
            first_pose,
            light_direction,
            color,
        } = input;
        let color = color.as_ref();
        check_input(&depth, &k, &self.config)?;
        if let Some(c) = color {
            if (c.width(), c.height()) != (k.width, k.height) {
                return Err(FusionError::ColorSizeMismatch {
                    got_w: c.width(),
                    got_h: c.height(),
                    w: k.width,
                    h: k.height,
                });
            }
        }
        let intensity = color
            .filter(|_| self.config.tracking.photometric_weight > 0.0)
            .map(|c| IntensityPyramid::from_color(c, LEVELS));
        let pyramid = DepthPyramid::new(
            &depth,
            &k,
            &self.config.tracking.bilateral,
            &self.config.depth_range,
        );
        let range = self.config.depth_range;
        // The model this frame is tracked against: the previous Gv, else V's raycast from the
        // last good pose; `None` before the first bootstrap.
        let predicted = self.tracker.last_good().map(|last_good| {
            self.previous_gv
                .take()
                .filter(|gv| gv.projection == arlight_core::Projection::Perspective(k))
                .unwrap_or_else(|| {
                    Arc::new(
                        Raycaster.raycast(&self.volume, &RaycastView::camera(k, last_good, range)),
                    )
                })
        });
        let report = match &predicted {
            Some(predicted) => {
                let volume = &self.volume;
                let photometric = match (&intensity, &self.previous_intensity) {
                    (Some(current), Some(reference)) => Some(Photometric {
                        current,
                        reference,
                        weight: self.config.tracking.photometric_weight,
                    }),
                    _ => None,
                };
                self.tracker
                    .track_with(&pyramid, predicted, photometric, |pose| {
                        Raycaster.raycast(volume, &RaycastView::camera(k, *pose, range))
                    })
            }
            None => self
                .tracker
                .bootstrap(first_pose.unwrap_or_else(|| self.config.initial_pose.to_se3())),
        };
        if report.status.integrates() {
            let pose = &report.t_world_camera;
            match &mut self.gpu {
                Some(gpu) => {
                    gpu.integrate(&mut self.volume, &depth, &k, pose)?;
                }
                None => {
                    self.integrator
                        .integrate(&mut self.volume, &depth, &k, pose);
                }
            }
        }
        let view = RaycastView::camera(k, report.t_world_camera, range);
        // Gv's rays start at the surface the last Gv and this frame's depth predict (module
        // `raycast`); a frame integrated at a pose other than the tracked one is not predicted.
        let starts = predicted
            .as_ref()
            .filter(|_| report.status.integrates())
            .and_then(|previous| {
                RayStarts::predict(
                    k,
                    &report.t_world_camera,
                    previous,
                    &depth,
                    self.volume.truncation(),
                )
            });
        let gv = Arc::new(match &starts {
            Some(starts) => Raycaster.raycast_from(&self.volume, &view, starts),
            None => Raycaster.raycast(&self.volume, &view),
        });
        let aux_config = &self.config.aux;
        let aux = if self.updates_aux_next() {
            aux_views(
                &self.volume,
                aux_config,
                &report.t_world_camera,
                light_direction,
            )
            .iter()
            .map(|view| Raycaster.raycast(&self.volume, view))
            .collect()
        } else {
            Vec::new()
        };
        self.previous_gv = Some(Arc::clone(&gv));
        self.previous_intensity = intensity.filter(|_| report.status.integrates());
        self.frames += 1;
        Ok(FusionOutput {
            t_world_camera: report.t_world_camera,
            status: report.status,
            icp: report.icp,
            gv,
            aux,
        })
    }
}

impl Stage for Fusion {
    type Input = FusionInput;
    type Output = FusionOutput;
    type Error = FusionError;

    fn name(&self) -> &'static str {
        SECTION
    }

    fn process(&mut self, input: FusionInput) -> Result<FusionOutput, FusionError> {
        self.fuse(input)
    }
}

fn check_input(
    depth: &DepthImage,
    k: &Intrinsics,
    config: &FusionConfig,
) -> Result<(), FusionError> {
    k.validate()?;
    if (depth.width(), depth.height()) != (k.width, k.height) {
        return Err(FusionError::SizeMismatch {
            got_w: depth.width(),
            got_h: depth.height(),
            w: k.width,
            h: k.height,
        });
    }
    let r = config.depth_range;
    if !depth
        .as_slice()
        .iter()
        .any(|&z| z.is_finite() && z >= r.min && z <= r.max)
    {
        return Err(FusionError::NoDepth {
            min: r.min,
            max: r.max,
        });
    }
    Ok(())
}
