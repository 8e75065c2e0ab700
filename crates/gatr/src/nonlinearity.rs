//! The scalar-gated nonlinearity (GATr reference code: `gatr/primitives/nonlinearities.py`): `y_c =
//! GELU_tanh(x_c[0]) x_c` for every
//! multivector channel (the gate is the channel's own invariant scalar component, so the map is
//! equivariant), and the exact erf GELU on the auxiliary scalars.

use candle_core::{Result, Tensor, D};

/// Applies GATr's gated GELU to `mv [..., C, 16]` and the erf GELU to `s`.
pub fn gated_gelu(mv: &Tensor, s: Option<&Tensor>) -> Result<(Tensor, Option<Tensor>)> {
    if mv.dims().last() != Some(&16) {
        candle_core::bail!(
            "gated_gelu: multivectors must be [..., 16], got {:?}",
            mv.dims()
        );
    }
    let gate = mv.narrow(D::Minus1, 0, 1)?.gelu()?;
    Ok((
        mv.broadcast_mul(&gate)?,
        s.map(Tensor::gelu_erf).transpose()?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Tensor};

    #[test]
    fn gelu_values_match_gatr_notes_section_10() {
        let one = Tensor::new(&[1.0f64], &Device::Cpu).unwrap();
        let tanh = one.gelu().unwrap().to_vec1::<f64>().unwrap()[0];
        let erf = one.gelu_erf().unwrap().to_vec1::<f64>().unwrap()[0];
        assert!((tanh - 0.841192).abs() < 5e-7, "GELU_tanh(1) = {tanh}");
        assert!((erf - 0.841345).abs() < 5e-7, "GELU_erf(1) = {erf}");
    }

    #[test]
    fn the_gate_is_the_tanh_gelu_of_the_scalar_component() {
        let mut v = vec![0.0f64; 32];
        v[0] = 1.0;
        v[5] = 2.0;
        v[16] = -0.5;
        v[30] = 3.0;
        let mv = Tensor::from_vec(v, (2, 16), &Device::Cpu).unwrap();
        let s = Tensor::new(&[1.0f64], &Device::Cpu).unwrap();
        let (y, ys) = gated_gelu(&mv, Some(&s)).unwrap();
        let y = y.flatten_all().unwrap().to_vec1::<f64>().unwrap();
        assert!((y[5] - 2.0 * 0.841192).abs() < 1e-6);
        let g = -0.5
            * 0.5
            * (1.0 + ((2.0 / std::f64::consts::PI).sqrt() * (-0.5 + 0.044715 * -0.125)).tanh());
        assert!((y[30] - 3.0 * g).abs() < 1e-12);
        assert!((ys.unwrap().to_vec1::<f64>().unwrap()[0] - 0.841345).abs() < 5e-7);
    }
}
