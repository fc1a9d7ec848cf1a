//! stub
use super::{IoError, ReadReport};
use crate::model::ModalModel;
pub fn read_npz<R: std::io::Read + std::io::Seek>(_r: R) -> Result<(ModalModel, ReadReport), IoError> { unimplemented!() }
pub fn write_npz<W: std::io::Write + std::io::Seek>(_m: &ModalModel, _w: W) -> Result<(), IoError> { unimplemented!() }
