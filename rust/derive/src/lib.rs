//! `#[derive(Patch)]` for chutesim-core's scenario types (`rust/core/src/config`): writing a
//! value at a resolved path straight into the typed scenario (`chutesim_core::mc::patch`),
//! generated from each type's own declaration so that its fields are listed once.
//!
//! - A struct with named fields: the path's first step is a field's document name (its serde
//!   name), the rest goes to that field. The struct itself is never written whole.
//! - An enum of unit variants (a name in the document): written whole only.
//! - An enum with fields (internally tagged): the first step names a field of the current
//!   variant; the tag itself is never a target.
//!
//! A field the scenario reads with `deserialize_with` is not written whole (its type's own
//! deserialiser might read it differently): that path falls back to the document route.
//! serde attributes this mapping cannot follow (`flatten`, `alias`, a container `rename_all`
//! other than `snake_case` on a struct) are compile errors, never silently missed paths.

use proc_macro::TokenStream;
use proc_macro2::TokenStream as Tokens;
use quote::quote;
use syn::{parse_macro_input, Attribute, Data, DeriveInput, Error, Fields, LitStr};

#[proc_macro_derive(Patch)]
pub fn derive_patch(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    expand(&input)
        .unwrap_or_else(Error::into_compile_error)
        .into()
}

/// What a field's serde attributes say about its path.
struct FieldAttrs {
    /// `rename = "..."`, if any.
    rename: Option<String>,
    /// Read with `deserialize_with`: not written whole.
    custom_deserializer: bool,
}

fn field_attrs(attrs: &[Attribute]) -> syn::Result<FieldAttrs> {
    let mut out = FieldAttrs {
        rename: None,
        custom_deserializer: false,
    };
    for attr in attrs.iter().filter(|a| a.path().is_ident("serde")) {
        attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("rename") {
                out.rename = Some(meta.value()?.parse::<LitStr>()?.value());
            } else if meta.path.is_ident("deserialize_with") || meta.path.is_ident("with") {
                out.custom_deserializer = true;
                let _ = meta.value()?.parse::<LitStr>()?;
            } else if meta.path.is_ident("flatten") || meta.path.is_ident("alias") {
                return Err(meta.error("Patch cannot follow this serde attribute"));
            } else if meta.input.peek(syn::Token![=]) {
                let _ = meta.value()?.parse::<syn::Expr>()?;
            }
            Ok(())
        })?;
    }
    Ok(out)
}

/// The container's `rename_all`, if any.
fn rename_all(attrs: &[Attribute]) -> syn::Result<Option<String>> {
    let mut out = None;
    for attr in attrs.iter().filter(|a| a.path().is_ident("serde")) {
        attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("rename_all") {
                out = Some(meta.value()?.parse::<LitStr>()?.value());
            } else if meta.input.peek(syn::Token![=]) {
                let _ = meta.value()?.parse::<syn::Expr>()?;
            }
            Ok(())
        })?;
    }
    Ok(out)
}

/// The match arms from a field list's document names to their fields' patches.
fn field_arms(fields: &Fields) -> syn::Result<(Vec<syn::Ident>, Vec<Tokens>)> {
    let Fields::Named(named) = fields else {
        if fields.is_empty() {
            return Ok((Vec::new(), Vec::new()));
        }
        return Err(Error::new_spanned(fields, "Patch needs named fields"));
    };
    let (mut idents, mut arms) = (Vec::new(), Vec::new());
    for field in &named.named {
        let ident = field.ident.clone().expect("named field");
        let attrs = field_attrs(&field.attrs)?;
        let key = attrs.rename.unwrap_or_else(|| ident.to_string());
        let patch = quote! { crate::mc::patch::Patch::patch(#ident, rest, value) };
        arms.push(if attrs.custom_deserializer {
            quote! {
                #key if rest.is_empty() => Err(crate::mc::patch::Miss),
                #key => #patch,
            }
        } else {
            quote! { #key => #patch, }
        });
        idents.push(ident);
    }
    Ok((idents, arms))
}

fn expand(input: &DeriveInput) -> syn::Result<Tokens> {
    let name = &input.ident;
    let container_rename = rename_all(&input.attrs)?;
    let body = match &input.data {
        Data::Struct(data) => {
            if container_rename.is_some() {
                return Err(Error::new_spanned(name, "Patch: rename_all on a struct"));
            }
            let (idents, arms) = field_arms(&data.fields)?;
            quote! {
                let #name { #(#idents),* } = self;
                match steps.split_first() {
                    Some((crate::mc::path::PathStep::Key(key), rest)) => match key.as_str() {
                        #(#arms)*
                        _ => Err(crate::mc::patch::Miss),
                    },
                    _ => Err(crate::mc::patch::Miss),
                }
            }
        }
        Data::Enum(data) if data.variants.iter().all(|v| v.fields.is_empty()) => quote! {
            if steps.is_empty() {
                crate::mc::patch::leaf(self, value)
            } else {
                Err(crate::mc::patch::Miss)
            }
        },
        Data::Enum(data) => {
            if container_rename
                .as_deref()
                .is_some_and(|r| r != "snake_case")
            {
                return Err(Error::new_spanned(
                    name,
                    "Patch: rename_all other than snake_case",
                ));
            }
            let mut variants = Vec::new();
            for variant in &data.variants {
                let v = &variant.ident;
                let (idents, arms) = field_arms(&variant.fields)?;
                variants.push(quote! {
                    #name::#v { #(#idents),* } => match key.as_str() {
                        #(#arms)*
                        _ => Err(crate::mc::patch::Miss),
                    },
                });
            }
            quote! {
                let Some((crate::mc::path::PathStep::Key(key), rest)) = steps.split_first() else {
                    return Err(crate::mc::patch::Miss);
                };
                match self {
                    #(#variants)*
                }
            }
        }
        Data::Union(_) => return Err(Error::new_spanned(name, "Patch: not for unions")),
    };
    Ok(quote! {
        impl crate::mc::patch::Patch for #name {
            #[allow(unused_variables)]
            fn patch(
                &mut self,
                steps: &[crate::mc::path::PathStep],
                value: &::serde_json::Value,
            ) -> crate::mc::patch::Patched {
                #body
            }
        }
    })
}
