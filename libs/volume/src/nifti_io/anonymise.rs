//! Removing what a NIfTI-1 file may carry about a patient besides the image: the free-text
//! header fields, the header extensions (some converters put the DICOM header there) and
//! the name and comment a gzip header may hold. Every other header byte and every voxel
//! byte stays as it was, so the data and the geometry are bit-identical.

use std::io::{Read, Write};
use std::path::Path;

use flate2::write::GzEncoder;
use flate2::Compression;

use super::read::open_checked;
use super::source::Source;
use crate::VolumeError;

/// The free-text fields of the NIfTI-1 header: name, byte offset, length (nifti1.h).
/// `data_type` and `db_name` are unused ANALYZE 7.5 fields, but converters do fill them.
pub const TEXT_FIELDS: [(&str, usize, usize); 5] =
    [("data_type", 4, 10), ("db_name", 14, 18), ("descrip", 148, 80), ("aux_file", 228, 24), ("intent_name", 328, 16)];

/// gzip header flags (RFC 1952) that announce text: FEXTRA, FNAME, FCOMMENT.
const GZIP_TEXT_FLAGS: u8 = 0x04 | 0x08 | 0x10;

/// What [`anonymise_nifti_bytes`] removed (never the removed text itself: a list of what was
/// removed is printed and may end up in logs).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct AnonymisedNifti {
    /// The text fields that held text, with the number of bytes that were not NUL or space.
    pub cleared_fields: Vec<(&'static str, usize)>,
    /// Bytes of header extensions (between byte 352 and `vox_offset`) set to zero, the
    /// extension flag cleared.
    pub extension_bytes: u64,
    /// Bytes after the voxel data, dropped.
    pub trailing_bytes: u64,
    /// Whether the gzip header carried a file name, comment or extra field (the output's
    /// gzip header is written fresh, without any).
    pub gzip_header_text: bool,
}

impl AnonymisedNifti {
    /// Whether anything was removed.
    pub fn removed_anything(&self) -> bool {
        !self.cleared_fields.is_empty() || self.extension_bytes > 0 || self.trailing_bytes > 0 || self.gzip_header_text
    }
}

/// The uncompressed bytes of a NIfTI-1 file (`.nii` or `.nii.gz` bytes in) with its text
/// fields and extensions blanked and anything after the voxel data dropped. The header is
/// checked as the readers check it (a scalar 3D or 4D volume); `name` is only used in messages.
pub fn anonymise_nifti_bytes(bytes: &[u8], name: impl AsRef<Path>) -> Result<(Vec<u8>, AnonymisedNifti), VolumeError> {
    let name = name.as_ref();
    let source = Source::Bytes { name, bytes };
    let (info, _) = open_checked(source)?;
    let required = info.required_bytes();
    let opened = source.open()?;
    let gzip_header_text = opened.gzip && bytes.get(3).is_some_and(|flags| flags & GZIP_TEXT_FLAGS != 0);
    let read_error = |e: std::io::Error| VolumeError::File {
        path: name.to_path_buf(),
        message: format!("truncated or corrupt file while reading it for anonymisation: {e}"),
    };
    let mut stream = opened.stream;
    // `required` was checked against what the bytes can hold before this allocation.
    let mut file = Vec::with_capacity(required as usize);
    (&mut stream).take(required).read_to_end(&mut file).map_err(read_error)?;
    if (file.len() as u64) < required {
        return Err(VolumeError::File {
            path: name.to_path_buf(),
            message: format!(
                "truncated: header fields dim/datatype/vox_offset claim {required} bytes, the file holds {}",
                file.len()
            ),
        });
    }
    let trailing_bytes = std::io::copy(&mut stream, &mut std::io::sink()).map_err(read_error)?;
    let mut removed = AnonymisedNifti { trailing_bytes, gzip_header_text, ..Default::default() };
    for (field, offset, len) in TEXT_FIELDS {
        let text = &mut file[offset..offset + len];
        let held = text.iter().filter(|&&c| c != 0 && c != b' ').count();
        if held > 0 {
            removed.cleared_fields.push((field, held));
        }
        text.fill(0);
    }
    let vox_offset = info.vox_offset as usize;
    let extensions = &mut file[348..vox_offset];
    if extensions[0] != 0 || extensions[4..].iter().any(|&b| b != 0) {
        removed.extension_bytes = (vox_offset - 352) as u64;
    }
    extensions.fill(0);
    Ok((file, removed))
}

/// Writes an anonymised copy of the NIfTI-1 file `src` to `dst` (gzip when `dst` ends in
/// `.gz`, atomically): [`anonymise_nifti_bytes`]. `src` and `dst` may be the same file.
pub fn anonymise_nifti(src: impl AsRef<Path>, dst: impl AsRef<Path>) -> Result<AnonymisedNifti, VolumeError> {
    let (src, dst) = (src.as_ref(), dst.as_ref());
    let bytes = std::fs::read(src).map_err(|source| VolumeError::Io { path: src.to_path_buf(), source })?;
    let (clean, removed) = anonymise_nifti_bytes(&bytes, src)?;
    let gz = dst.file_name().is_some_and(|n| n.to_string_lossy().to_ascii_lowercase().ends_with(".gz"));
    vt_atomic_file::write_with(dst, |file| {
        if gz {
            let mut encoder = GzEncoder::new(file, Compression::new(6));
            encoder.write_all(&clean)?;
            encoder.finish()?;
        } else {
            file.write_all(&clean)?;
        }
        Ok(())
    })
    .map_err(|source| VolumeError::Io { path: dst.to_path_buf(), source })?;
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{read_gray, write_gray, Geometry, GrayVolume, Volume, VoxelType};
    use flate2::GzBuilder;
    use nalgebra::Rotation3;

    const SECRETS: [&[u8]; 6] =
        [b"DOE^JANE", b"1961-02-03", b"MRN 123456", b"jane.aux", b"DOEINTENT", b"dicom-tag-DOE"];

    fn contains(haystack: &[u8], needle: &[u8]) -> bool {
        haystack.windows(needle.len()).any(|w| w == needle)
    }

    /// A float32 volume written by our writer, then given identifying header text, a
    /// 24-byte extension (ecode 2, DICOM) and trailing bytes, as another tool might.
    fn identifying_file() -> (GrayVolume, Vec<u8>) {
        let r = Rotation3::from_euler_angles(0.2, -0.1, 0.4).into_inner();
        let g = Geometry::with_direction([4, 3, 2], [0.7, 0.8, 1.1], [-12.5, 3.0, 40.25], r).unwrap();
        let v = Volume::from_vec(g, (0..24).map(|n| n as f32 * 1.5 - 7.0).collect()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("v.nii");
        write_gray(&p, &v, VoxelType::F32).unwrap();
        let clean = std::fs::read(&p).unwrap();
        let mut raw = clean[..348].to_vec();
        let put = |raw: &mut Vec<u8>, at: usize, text: &[u8]| raw[at..at + text.len()].copy_from_slice(text);
        put(&mut raw, 148, b"DOE^JANE 1961-02-03 MRN 123456");
        put(&mut raw, 228, b"jane.aux");
        put(&mut raw, 328, b"DOEINTENT");
        put(&mut raw, 14, b"MRN 123456");
        put(&mut raw, 108, &376f32.to_le_bytes());
        raw.extend_from_slice(&[1, 0, 0, 0]);
        raw.extend_from_slice(&24i32.to_le_bytes());
        raw.extend_from_slice(&2i32.to_le_bytes());
        raw.extend_from_slice(b"dicom-tag-DOE\0\0\0");
        raw.extend_from_slice(&clean[352..]);
        raw.extend_from_slice(b"DOE^JANE");
        (v, raw)
    }

    #[test]
    fn text_extensions_and_trailing_bytes_go_voxels_and_geometry_stay() {
        let (volume, raw) = identifying_file();
        let dir = tempfile::tempdir().unwrap();
        let src = dir.path().join("DOE.nii.gz");
        let mut gz =
            GzBuilder::new().filename("DOE^JANE.nii").comment("MRN 123456").write(Vec::new(), Compression::fast());
        gz.write_all(&raw).unwrap();
        std::fs::write(&src, gz.finish().unwrap()).unwrap();
        assert!(read_header_of(&src).has_text_fields);

        for out_name in ["a.nii", "a.nii.gz"] {
            let dst = dir.path().join(out_name);
            let removed = anonymise_nifti(&src, &dst).unwrap();
            assert_eq!(removed.cleared_fields, [("db_name", 9), ("descrip", 27), ("aux_file", 8), ("intent_name", 9)]);
            assert_eq!((removed.extension_bytes, removed.trailing_bytes, removed.gzip_header_text), (24, 8, true));
            let stored = std::fs::read(&dst).unwrap();
            let (plain, again) = anonymise_nifti_bytes(&stored, &dst).unwrap();
            assert!(!again.removed_anything(), "{again:?}");
            for secret in SECRETS {
                assert!(!contains(&stored, secret) && !contains(&plain, secret), "{}", String::from_utf8_lossy(secret));
            }
            // Every byte but the text fields and the extensions is the original's.
            assert_eq!(plain.len(), 376 + 24 * 4);
            let text_byte = |n: usize| TEXT_FIELDS.iter().any(|&(_, o, l)| (o..o + l).contains(&n));
            for n in (0..348).filter(|&n| !text_byte(n)) {
                assert_eq!(plain[n], raw[n], "header byte {n}");
            }
            assert!(plain[348..376].iter().all(|&b| b == 0));
            assert_eq!(plain[376..], raw[376..376 + 96]);
            let (back, original) = (read_gray(&dst, None).unwrap(), read_gray(&src, None).unwrap());
            assert!(!read_header_of(&dst).has_text_fields);
            assert_eq!(back.geometry(), original.geometry());
            let bits = |v: &GrayVolume| v.data().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&back), bits(&original));
            assert_eq!(bits(&back), bits(&volume));
        }
    }

    fn read_header_of(path: &Path) -> crate::NiftiInfo {
        crate::read_header(path).unwrap()
    }

    #[test]
    fn a_truncated_or_forged_file_is_an_error_naming_the_file() {
        let (_, raw) = identifying_file();
        let short = anonymise_nifti_bytes(&raw[..400], "short.nii").unwrap_err().to_string();
        assert!(short.contains("short.nii") && short.contains("claim"), "{short}");
        let mut forged = raw.clone();
        forged[42..44].copy_from_slice(&32767i16.to_le_bytes());
        let huge = anonymise_nifti_bytes(&forged, "forged.nii").unwrap_err().to_string();
        assert!(huge.contains("forged.nii") && huge.contains("claim"), "{huge}");
    }
}
