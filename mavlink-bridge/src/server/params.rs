//! The parameter protocol's replies.

use super::*;

impl Server<'_> {
    pub(super) fn param_value(&self, index: usize) -> Option<MavMessage> {
        let params = self.vehicle.params.borrow();
        let d = params.descriptor(index)?;
        let value = params.value(index)?;
        Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: value as f32,
            param_count: params.len().min(usize::from(u16::MAX)) as u16,
            param_index: index.min(usize::from(u16::MAX)) as u16,
            param_id: d.name.into(),
            param_type: match d.kind {
                ParamKind::Float => MavParamType::MAV_PARAM_TYPE_REAL32,
                ParamKind::Int => MavParamType::MAV_PARAM_TYPE_INT32,
            },
        }))
    }
}
