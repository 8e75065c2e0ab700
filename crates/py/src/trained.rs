//! `gagrasp.Model`: a trained checkpoint's network, sampling grasps for a mesh or a point cloud.

use crate::errors::{detached, guarded, Failure, Outcome};
use crate::inputs::{existing_path, path_or_array, Input};
use crate::options::{real, Options};
use crate::outputs::grasp_array;
use crate::sampling;
use hand::HandModel;
use model::pipeline::{load_denoiser, sample_object, SampleObject, DEFAULT_SCALE};
use model::progress::Silent;
use model::{Checkpoint, GraspDenoiser, SamplerOptions};
use numpy::PyArray2;
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ffi::CString;
use std::path::PathBuf;
use std::sync::Arc;

/// A trained GAGrasp network (the EMA weights of a checkpoint) for the built-in ShadowHand.
///
/// `Model.load()` loads the shipped model; `Model.load(path)` a checkpoint directory or a
/// training output directory.
#[pyclass(frozen, module = "gagrasp")]
pub struct Model {
    ckpt: Checkpoint,
    net: GraspDenoiser,
    hand: Arc<HandModel>,
}

/// The point cloud the model sees, when one is given instead of the mesh's surface samples.
enum Cloud {
    File(PathBuf),
    Points(&'static str, Vec<[f64; 3]>),
}

/// The object of a `sample` call as given, loaded without the GIL.
struct ObjectSpec {
    mesh: Option<PathBuf>,
    cloud: Option<Cloud>,
}

impl ObjectSpec {
    fn from_args(
        py: Python<'_>,
        mesh: Option<&Bound<'_, PyAny>>,
        cloud: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let invalid = |message: &str| Failure::invalid(message).into_py(py);
        let as_cloud = |input: Input, what: &'static str| -> PyResult<Cloud> {
            Ok(match input {
                Input::Path(p) => Cloud::File(p),
                Input::Array(a) => Cloud::Points(what, a.points(what).map_err(|f| f.into_py(py))?),
            })
        };
        let mesh = mesh.map(|m| path_or_array(m, "mesh")).transpose()?;
        let cloud = cloud.map(|c| path_or_array(c, "cloud")).transpose()?;
        match (mesh, cloud) {
            (Some(Input::Array(_)), Some(_)) => Err(invalid(
                "mesh: give the mesh as a file (STL/OBJ/PLY) when cloud is given",
            )),
            (Some(Input::Path(m)), cloud) => Ok(ObjectSpec {
                mesh: Some(m),
                cloud: cloud.map(|c| as_cloud(c, "cloud")).transpose()?,
            }),
            (Some(points), None) => Ok(ObjectSpec {
                mesh: None,
                cloud: Some(as_cloud(points, "mesh")?),
            }),
            (None, Some(c)) => Ok(ObjectSpec {
                mesh: None,
                cloud: Some(as_cloud(c, "cloud")?),
            }),
            (None, None) => Err(invalid(
                "mesh: give a mesh file (STL/OBJ/PLY), an (N, 3) point cloud, or cloud=",
            )),
        }
    }

    /// The object, its files read and its coordinates multiplied by `scale`.
    fn load(self, scale: f64) -> Outcome<SampleObject> {
        let cloud_file = match &self.cloud {
            Some(Cloud::File(p)) => Some(p.as_path()),
            _ => None,
        };
        let mut object = SampleObject::load(self.mesh.as_deref(), cloud_file, scale)?;
        if let Some(Cloud::Points(what, points)) = self.cloud {
            // scaled before the cloud is checked, so a cloud in millimetres passes its size check
            let points = points
                .iter()
                .map(|&p| geom::vec3::scale(p, scale))
                .collect();
            object.cloud = Some(geom::PointCloud::new(what, points)?);
        }
        Ok(object)
    }
}

/// `sample`'s options about the object besides `mesh`.
const OBJECT_OPTIONS: [&str; 2] = ["cloud", "scale"];

#[pymethods]
impl Model {
    /// Loads a checkpoint: the shipped model when `path` is None (the source tree's
    /// `checkpoints/gagrasp`, else the copy built into the package, unpacked once into
    /// `$GAGRASP_CACHE`, `$XDG_CACHE_HOME/gagrasp` or `~/.cache/gagrasp`).
    #[staticmethod]
    #[pyo3(signature = (path=None))]
    fn load(py: Python<'_>, path: Option<&Bound<'_, PyAny>>) -> PyResult<Model> {
        guarded(py, || {
            let dir = path.map(|p| existing_path(p, "path")).transpose()?;
            detached(py, move || {
                let dir = match dir {
                    Some(d) => d,
                    None => model::shipped::checkpoint()?,
                };
                let hand = crate::shadowhand::get()?;
                let ckpt = Checkpoint::open(&dir)?;
                let net = load_denoiser(&ckpt, hand.clone())?;
                Ok(Model { ckpt, net, hand })
            })
        })
    }

    /// Samples `n` grasps `[t 3, r6 6, q 24]` (object frame, metres and radians) as an
    /// `(n, 33)` float64 array. `mesh` is a mesh file (STL/OBJ/PLY: the model sees samples of
    /// its surface, physics guidance uses it) or an `(N, 3)` point cloud; `cloud` (a file or an
    /// array) is a cloud to show the model instead of the mesh's samples. `scale` multiplies the
    /// object's coordinates (0.001 for millimetres). The other options are `gagrasp sample`'s
    /// flags with the same defaults (`sampler_defaults()`): guidance, guidance_last,
    /// guidance_clip, guidance_penetration, ddim, eta, guide_at, batch. The same seed gives the
    /// same grasps as `gagrasp sample --seed`.
    #[pyo3(signature = (mesh=None, n=None, seed=None, **opts))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        mesh: Option<&Bound<'py, PyAny>>,
        n: Option<&Bound<'py, PyAny>>,
        seed: Option<&Bound<'py, PyAny>>,
        opts: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guarded(py, || {
            let known: Vec<&str> = OBJECT_OPTIONS
                .into_iter()
                .chain(sampling::NAMES.into_iter().skip(2))
                .collect();
            let given = Options::new("sample", opts, &known)?
                .with("n", n)
                .with("seed", seed);
            let settings = sampling::settings(&given)?;
            let options: SamplerOptions = settings
                .options()
                .map_err(|e| Failure::from(e).into_py(py))?;
            let polish = settings
                .polish()
                .map_err(|e| Failure::from(e).into_py(py))?;
            let scale = match given.get("scale") {
                Some(v) => real("scale", v)?,
                None => DEFAULT_SCALE,
            };
            let spec = ObjectSpec::from_args(py, mesh, given.get("cloud"))?;
            if options.guidance > 0.0 && spec.mesh.is_none() {
                return Err(Failure::invalid(
                    "guidance: physics guidance needs the object's surface: give mesh as a mesh file (STL/OBJ/PLY)",
                )
                .into_py(py));
            }
            let sampled = detached(py, || {
                let object = spec.load(scale)?;
                Ok(sample_object(
                    &self.net,
                    &self.ckpt,
                    &self.hand,
                    &object,
                    &options,
                    polish.as_ref(),
                    &Silent,
                )?)
            })?;
            for warning in &sampled.warnings {
                let text = CString::new(warning.replace('\0', " "))?;
                PyErr::warn(py, &py.get_type::<PyUserWarning>(), &text, 1)?;
            }
            grasp_array(py, &sampled.grasps)
        })
    }

    /// The hand's joint names, in the order of a grasp's 24 joint values.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.ckpt.meta.joint_names.clone()
    }

    /// The checkpoint directory.
    #[getter]
    fn checkpoint(&self) -> String {
        self.ckpt.dir.display().to_string()
    }

    /// Points of the object cloud the network sees.
    #[getter]
    fn cloud_points(&self) -> usize {
        self.ckpt.meta.model.cloud_points
    }

    fn __repr__(&self) -> String {
        format!("gagrasp.Model.load({:?})", self.checkpoint())
    }
}
