//! stub
use super::{IoError, ReadReport};
use crate::model::ModalModel;
pub fn read_csv<R: std::io::BufRead>(_r: R) -> Result<(ModalModel, ReadReport), IoError> { unimplemented!() }
pub fn write_csv<W: std::io::Write>(_m: &ModalModel, _w: W) -> Result<(), IoError> { unimplemented!() }
