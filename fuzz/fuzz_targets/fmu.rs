//! The FMU's entry points (FMI 2 and FMI 3) called in random order with random value
//! references and values, on an instance of the packaged example model. Every call returns
//! a status (no panic escapes, no crash); outputs read with OK are finite; after Reset the
//! instance initialises and steps again.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::ffi::{c_void, CString};
use std::sync::OnceLock;
use tendon_fmu::{fmi2, fmi3};

fn resources() -> &'static (CString, CString, CString) {
    static R: OnceLock<(CString, CString, CString)> = OnceLock::new();
    R.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("tendon-fuzz-fmu-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = include_str!("../../models/muscle/ecrl_to_two_tendons.toml");
        std::fs::write(dir.join("model.toml"), text).unwrap();
        let model = tendon_model::Model::parse(text, "model", 32, 64).unwrap();
        let token = tendon_fmu::variables::token(&tendon_fmu::variables::variables(&model));
        (
            CString::new(format!("file://{}", dir.display())).unwrap(),
            CString::new(format!("{}/", dir.display())).unwrap(),
            CString::new(token).unwrap(),
        )
    })
}

fn real(b: &mut std::slice::Iter<u8>) -> f64 {
    let mut x = [0u8; 8];
    for v in x.iter_mut() {
        *v = *b.next().unwrap_or(&0);
    }
    if x[0] % 4 == 0 {
        f64::from_le_bytes(x)
    } else {
        (x[1] as f64 - 128.0) / 64.0
    }
}

fuzz_target!(|data: &[u8]| {
    let (uri, path, token) = resources();
    let mut b = data.iter();
    let v3 = b.next().unwrap_or(&0) % 2 == 1;
    let name = CString::new("fuzz").unwrap();
    unsafe {
        let c: *mut c_void = if v3 {
            fmi3::fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                path.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                None,
                std::ptr::null_mut(),
            )
        } else {
            fmi2::fmi2Instantiate(
                name.as_ptr(),
                1,
                token.as_ptr(),
                uri.as_ptr(),
                std::ptr::null(),
                0,
                0,
            )
        };
        assert!(!c.is_null());
        let mut t = 0.0;
        while let Some(op) = b.next() {
            let vr = [*b.next().unwrap_or(&0) as u32 % 50];
            let x = real(&mut b);
            let s = if v3 {
                match op % 9 {
                    0 => fmi3::fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
                    1 => fmi3::fmi3ExitInitializationMode(c),
                    2 => fmi3::fmi3SetFloat64(c, vr.as_ptr(), 1, &x, 1),
                    3 => {
                        let mut v = 0.0;
                        let s = fmi3::fmi3GetFloat64(c, vr.as_ptr(), 1, &mut v, 1);
                        assert!(s != 0 || v.is_finite());
                        s
                    }
                    4 => {
                        let (mut e, mut te, mut er, mut last) = (false, false, false, 0.0);
                        let s = fmi3::fmi3DoStep(
                            c,
                            t,
                            x.abs().min(0.1),
                            true,
                            &mut e,
                            &mut te,
                            &mut er,
                            &mut last,
                        );
                        if s == 0 {
                            t = last;
                        }
                        s
                    }
                    5 => fmi3::fmi3SetBoolean(c, vr.as_ptr(), 1, &(x > 0.0), 1),
                    6 => {
                        t = 0.0;
                        fmi3::fmi3Reset(c)
                    }
                    7 => {
                        let mut st: *mut c_void = std::ptr::null_mut();
                        let s = fmi3::fmi3GetFMUState(c, &mut st);
                        if s == 0 {
                            let mut size = 0usize;
                            fmi3::fmi3SerializedFMUStateSize(c, st, &mut size);
                            let mut bytes = vec![0u8; size];
                            fmi3::fmi3SerializeFMUState(c, st, bytes.as_mut_ptr(), size);
                            if let Some(k) = bytes.get_mut(x.abs() as usize % size.max(1)) {
                                *k ^= op; // a corrupted blob must be refused, not crash
                            }
                            let mut back: *mut c_void = std::ptr::null_mut();
                            fmi3::fmi3DeserializeFMUState(c, bytes.as_ptr(), size, &mut back);
                            fmi3::fmi3FreeFMUState(c, &mut back);
                            fmi3::fmi3FreeFMUState(c, &mut st);
                        }
                        s
                    }
                    _ => fmi3::fmi3Terminate(c),
                }
            } else {
                match op % 9 {
                    0 => fmi2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
                    1 => {
                        let s = fmi2::fmi2EnterInitializationMode(c);
                        if s == 0 {
                            fmi2::fmi2ExitInitializationMode(c)
                        } else {
                            s
                        }
                    }
                    2 => fmi2::fmi2SetReal(c, vr.as_ptr(), 1, &x),
                    3 => {
                        let mut v = 0.0;
                        let s = fmi2::fmi2GetReal(c, vr.as_ptr(), 1, &mut v);
                        assert!(s != 0 || v.is_finite());
                        s
                    }
                    4 => {
                        let h = x.abs().min(0.1);
                        let s = fmi2::fmi2DoStep(c, t, h, 1);
                        if s == 0 {
                            t += h;
                        }
                        s
                    }
                    5 => fmi2::fmi2SetBoolean(c, vr.as_ptr(), 1, &((x > 0.0) as i32)),
                    6 => {
                        t = 0.0;
                        fmi2::fmi2Reset(c)
                    }
                    7 => fmi2::fmi2GetReal(c, std::ptr::null(), 1, std::ptr::null_mut()),
                    _ => fmi2::fmi2Terminate(c),
                }
            };
            assert!((0..=4).contains(&s), "status {s}");
        }
        if v3 {
            fmi3::fmi3FreeInstance(c)
        } else {
            fmi2::fmi2FreeInstance(c)
        }
    }
});
