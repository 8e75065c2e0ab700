//! Grasp files: the real GenDexGrasp `.pt` files, MultiDex `.pt` round trips (bit-exact), JSON, NPZ,
//! a stdlib-Python cross-check of the written `.pt`, and bad inputs.

mod common;

use common::{shared, tmp};
use hand::io::{
    parse_npy, read_npy, GraspFile, MultiDexFile, MultiDexItem, NpyArray, Pickle, TorchFile,
};
use hand::{GraspSet, HandError, HandModel};

fn sample_items(n: usize, ur: bool) -> Vec<MultiDexItem> {
    (0..n)
        .map(|i| MultiDexItem {
            q: (0..33)
                .map(|k| ((i * 33 + k) as f32 * 0.013 - 0.2).sin() as f64)
                .collect(),
            object: ["contactdb+alarm_clock", "ycb+lemon"][i % 2].into(),
            robot: if ur {
                String::new()
            } else {
                "shadowhand".into()
            },
            object_rotation: ur.then(|| {
                hand::pose::rpy_matrix([0.1 * i as f64, 0.2, 0.3])
                    .map(|r| r.map(|v| v as f32 as f64))
            }),
        })
        .collect()
}

#[test]
fn real_gendexgrasp_pt_files_load() {
    let Some(data) = shared() else { return };
    let dir = data.join("reference/gendexgrasp_apple_grasps");
    let NpyArray::Numeric {
        shape,
        data: finals,
    } = read_npy(dir.join("apple_final_q.npy")).unwrap()
    else {
        panic!()
    };
    assert_eq!(shape, [52, 32, 33]);
    for (i, name) in ["tra-contactdb+apple-0.pt", "tra-contactdb+apple-1.pt"]
        .iter()
        .enumerate()
    {
        let f = TorchFile::read(dir.join("raw").join(name)).unwrap();
        assert_eq!(
            f.root.get("object_name").and_then(Pickle::as_str),
            Some("contactdb+apple")
        );
        assert_eq!(
            f.root.get("i_sample").and_then(Pickle::as_int),
            Some(i as i64)
        );
        let (shape, q) = f.tensor(f.root.get("q_tra").unwrap(), "q_tra").unwrap();
        assert_eq!(shape, [32, 1, 33]);
        // the stored view is the last optimisation step: it equals the published final grasps bit for bit
        assert_eq!(q[..], finals[i * 32 * 33..(i + 1) * 32 * 33]);
        let (eshape, energy) = f.tensor(f.root.get("energy").unwrap(), "energy").unwrap();
        assert_eq!((eshape, energy.len()), (vec![32], 32));
        assert!(energy.iter().all(|e| e.is_finite()));
    }
}

#[test]
fn multidex_pt_round_trip_is_bit_exact() {
    for ur in [false, true] {
        let file = MultiDexFile::new("shadowhand", sample_items(7, ur));
        let path = tmp(&format!("multidex_{ur}.pt"));
        file.write(&path).unwrap();
        let back = MultiDexFile::read(&path, 33).unwrap();
        assert_eq!(back, file);
        assert_eq!(back.info.get("num_total").and_then(Pickle::as_int), Some(7));
        let bytes = std::fs::read(&path).unwrap();
        back.write(&path).unwrap();
        assert_eq!(
            std::fs::read(&path).unwrap(),
            bytes,
            "a re-written file differs"
        );
    }
}

/// Loads a written `.pt` with nothing but Python's zipfile and pickle (no torch), resolving tensors
/// through a stub `_rebuild_tensor_v2`, and compares the values.
#[test]
fn written_pt_reads_in_stdlib_python() {
    let have_python = std::process::Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !have_python {
        println!("skipped: python3 not found");
        return;
    }
    let file = MultiDexFile::new("shadowhand", sample_items(3, false));
    let path = tmp("python_check.pt");
    file.write(&path).unwrap();
    let script = r#"
import pickle, struct, sys, zipfile, collections
z = zipfile.ZipFile(sys.argv[1])
prefix = [n for n in z.namelist() if n.endswith('data.pkl')][0][:-len('data.pkl')]
class Storage:
    def __init__(self, dtype): self.dtype = dtype
def rebuild(storage, offset, size, stride, requires_grad, hooks):
    raw = z.read(prefix + 'data/' + storage[2])
    vals = struct.unpack('<%df' % (len(raw) // 4), raw)
    return [vals[offset + i * stride[0]] for i in range(size[0])]
class U(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) == ('torch._utils', '_rebuild_tensor_v2'): return rebuild
        if (module, name) == ('collections', 'OrderedDict'): return collections.OrderedDict
        if module == 'torch': return name
        raise pickle.UnpicklingError(module + '.' + name)
    def persistent_load(self, pid): return pid
d = U(z.open(prefix + 'data.pkl')).load()
assert z.read(prefix + 'version').strip() == b'3'
for q, obj, robot in d['metadata']:
    print(obj, robot, ' '.join(repr(v) for v in q))
print('total', d['info']['num_total'])
"#;
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.last(), Some(&"total 3"));
    for (item, line) in file.items.iter().zip(&lines) {
        let cols: Vec<&str> = line.split(' ').collect();
        assert_eq!((cols[0], cols[1]), (item.object.as_str(), "shadowhand"));
        let q: Vec<f64> = cols[2..].iter().map(|c| c.parse().unwrap()).collect();
        assert_eq!(q, item.q);
    }
}

#[test]
fn json_and_npz_round_trip_and_reorder_joints() {
    let hand = HandModel::shadowhand().unwrap();
    let items = sample_items(4, false);
    let grasps = GraspSet::from_rows(24, items.iter().map(|i| &i.q)).unwrap();
    let mut file = GraspFile::new(
        &hand,
        &grasps,
        items.iter().map(|i| i.object.clone()).collect(),
    );
    file.extra
        .insert("energy".into(), serde_json::json!([1.0, 2.0, 3.0, 4.0]));
    let json = tmp("grasps.json");
    file.write(&json).unwrap();
    let back = GraspFile::read(&json).unwrap();
    assert_eq!(back, file);
    let npz = tmp("grasps.npz");
    file.write_npz(&npz).unwrap();
    let from_npz = GraspFile::read_npz(&npz).unwrap();
    assert_eq!(
        (
            from_npz.grasps.clone(),
            from_npz.objects.clone(),
            from_npz.joint_names.clone()
        ),
        (
            file.grasps.clone(),
            file.objects.clone(),
            file.joint_names.clone()
        )
    );
    // joints listed in another order come back in the hand's order
    let mut shuffled = file.clone();
    shuffled.joint_names.swap(0, 23);
    for g in &mut shuffled.grasps {
        g.swap(9, 32);
    }
    assert_eq!(shuffled.grasps_for(&hand, "shuffled").unwrap(), grasps);
}

fn assert_names(e: HandError, path: &std::path::Path, needle: &str) {
    let s = e.to_string();
    assert!(
        s.contains(&path.display().to_string()) && s.contains(needle),
        "{s}"
    );
}

#[test]
fn bad_grasp_files_give_clear_errors() {
    let hand = HandModel::shadowhand().unwrap();
    let good = MultiDexFile::new("shadowhand", sample_items(2, false));
    let path = tmp("bad.pt");
    good.write(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    assert_names(MultiDexFile::read(&path, 33).unwrap_err(), &path, "zip");
    std::fs::write(&path, b"GIF89a not a checkpoint").unwrap();
    assert_names(
        MultiDexFile::read(&path, 33).unwrap_err(),
        &path,
        "wrong magic",
    );
    good.write(&path).unwrap();
    assert_names(
        MultiDexFile::read(&path, 30).unwrap_err(),
        &path,
        "30 floats",
    );
    let mut nan = good.clone();
    nan.items[1].q[4] = f64::NAN;
    nan.write(&path).unwrap();
    assert_names(
        MultiDexFile::read(&path, 33).unwrap_err(),
        &path,
        "metadata[1][0][4]",
    );

    let json = tmp("bad.json");
    let one = GraspSet::from_flat(24, vec![0.0; 33]).unwrap();
    let mut file = GraspFile::new(&hand, &one, vec!["ycb+lemon".into()]);
    file.joint_names[3] = "XXJ9".into();
    file.write(&json).unwrap();
    let e = GraspFile::read(&json)
        .unwrap()
        .grasps_for(&hand, &json.display().to_string())
        .unwrap_err();
    assert!(
        matches!(e, HandError::UnknownJoint { ref name, .. } if name == "XXJ9"),
        "{e}"
    );
    std::fs::write(
        &json,
        r#"{"layout": "multidex33", "joint_names": ["a"], "grasps": [[1, 2]], "objects": ["x"]}"#,
    )
    .unwrap();
    assert_names(
        GraspFile::read(&json).unwrap_err(),
        &json,
        "grasps[0] of 10 floats",
    );
    std::fs::write(
        &json,
        r#"{"layout": "other", "joint_names": [], "grasps": [], "objects": []}"#,
    )
    .unwrap();
    assert_names(GraspFile::read(&json).unwrap_err(), &json, "layout");
    std::fs::write(&json, r#"{"layout": "multidex33", "joint_names": [], "grasps": [[0,0,0,1,0,0,0,1,NaN]], "objects": ["x"]}"#).unwrap();
    assert_names(GraspFile::read(&json).unwrap_err(), &json, "grasp JSON");
    std::fs::write(&json, r#"{"layout": "multidex33", "joint_names": [], "grasps": [[0,0,0,1,0,0,0,1,0]], "objects": []}"#).unwrap();
    assert_names(GraspFile::read(&json).unwrap_err(), &json, "one per grasp");

    assert!(parse_npy(b"\x93NUMPX\x01\x00", "x.npy")
        .unwrap_err()
        .to_string()
        .contains("magic"));
    let mut npy = hand::io::npy_f64(&[2, 2], &[1.0, 2.0, 3.0, 4.0]);
    npy.truncate(npy.len() - 3);
    assert!(parse_npy(&npy, "t.npy")
        .unwrap_err()
        .to_string()
        .contains("truncated"));
}
