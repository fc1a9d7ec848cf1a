//! stub
use super::{IoError, ReadReport};
use crate::model::ModalModel;
pub fn read_json<R: std::io::Read>(_r: R) -> Result<(ModalModel, ReadReport), IoError> { unimplemented!() }
pub fn write_json<W: std::io::Write>(_m: &ModalModel, _w: W) -> Result<(), IoError> { unimplemented!() }
