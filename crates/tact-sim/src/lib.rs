//! Closed-loop validation in MuJoCo.
#[cfg(test)]
mod tests {
    #[test]
    fn loads() {
        let m = mujoco_rs::prelude::MjModel::from_xml_string("<mujoco><worldbody><body><joint/><geom size='0.1'/></body></worldbody></mujoco>").unwrap();
        assert_eq!(m.ffi().nq, 1);
    }
}
